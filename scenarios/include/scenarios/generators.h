#pragma once

#include <stdexcept>
#include <string>

#include "models/climbot.h"
#include "models/truss.h"
#include "scenarios/scenario.h"

namespace climb::scenarios {

/// A bad generator parameter. what() reads "GenerateTruss: <param>: <detail>";
/// the scenario loader uses `param` to point at the line of that key.
class GeneratorError : public std::invalid_argument {
 public:
  GeneratorError(std::string param, std::string detail);
  const std::string& param() const { return param_; }
  /// "<value> is not allowed; expected <rule>", without the parameter name.
  const std::string& detail() const { return detail_; }

 private:
  std::string param_;
  std::string detail_;
};

/// Checks `params` (type, ranges, and the member lengths they imply) without
/// building anything. Throws GeneratorError.
void ValidateGeneratorParams(const GeneratorParams& params,
                             const models::ClimbotParams& robot = {});

/// Builds the truss that `params` describes (type random, ladder,
/// scaffold_bay, tower or girder). Deterministic for a given params (including
/// the seed). The result passes models::ValidateTruss; members meet only at box
/// linkers and every member shares a linker with another one, so the robot can
/// transfer between them at the joints. The truss stands on a ground at z = 0
/// (every linker at least 0.1 m above it). Throws GeneratorError (a
/// std::invalid_argument) naming the bad parameter, value and allowed range.
///
/// Ids: random m0..m{N-1} and linkers l0..; ladder rung0.. (bottom to top),
/// left0.., right0.. (rail segments, bottom to top), linkers nl0.., nr0..;
/// scaffold_bay standard<corner>_<lift>, ledger<side>_<lift>,
/// transom<side>_<lift>, brace, linkers n<corner>_<level>; tower
/// leg<corner>_<lift>, beam<face>_<lift> (at the top of the lift),
/// diag<face>_<lift>, linkers n<corner>_<level>; girder post0, post1,
/// bottom<i>, top<i>, diag<i>, vertical<i> (pratt), linkers nb<i>, nt<i>,
/// nf0, nf1.
models::Truss GenerateTruss(const GeneratorParams& params,
                            const models::ClimbotParams& robot = {});

}  // namespace climb::scenarios
