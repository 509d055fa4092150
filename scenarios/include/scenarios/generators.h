#pragma once

#include "models/climbot.h"
#include "models/truss.h"
#include "scenarios/scenario.h"

namespace climb::scenarios {

/// Builds the truss that `params` describes (type random, ladder or
/// scaffold_bay). Deterministic for a given params (including the seed).
/// The result passes models::ValidateTruss; members meet only at box linkers
/// and every member shares a linker with another one, so the robot can
/// transfer between them at the joints. Throws ScenarioError-free
/// std::invalid_argument naming the bad parameter, value and allowed range.
models::Truss GenerateTruss(const GeneratorParams& params,
                            const models::ClimbotParams& robot = {});

}  // namespace climb::scenarios
