#pragma once

// The robot looks before it grasps: the before_approach hook of a climb on
// the `online` model (see scenarios::LookOptions).

#include <memory>
#include <string>
#include <vector>

#include "models/climbot.h"
#include "models/truss.h"
#include "planner/planner.h"
#include "scenarios/climb.h"
#include "sensors/renderer.h"
#include "sim/execution.h"
#include "sim/world.h"

namespace climb::scenarios::internal {

/// How close to another modelled member's surface, or a modelled linker, a
/// point is that structure's rather than the target's (m): a model's
/// surfaces are good to a few mm, and the target's own points near a linker
/// are few.
constexpr double kOtherMargin = 0.01;

/// The hand camera's pose in its gripper's grasp frame: at `mount`, looking
/// along −z_G with the image's x along x_G.
Eigen::Isometry3d MountPose(const Eigen::Vector3d& mount);

/// What closed jaws with their grasp frame at X_WG measure (tem::HeldGrasp):
/// the member's axis through the grasp centre along x_G, the radius the jaw
/// opening gives. The jaws cover half the gripper's diameter each side; the
/// gripper and the I module next to it (masked out of a scan) hide up to two
/// diameters more.
tem::HeldGrasp JawsGrasp(const Eigen::Isometry3d& X_WG, double radius,
                         const models::ClimbotParams& params);

/// `camera.frames` frames of the hand camera at X_WO in the true scene
/// (robot pixels dropped), back-projected, each point with its axial σ.
tem::WeightedPoints TakeFrames(sim::World& world, sensors::Renderer& renderer,
                               const models::Truss& truth,
                               const sensors::HandCamera& camera,
                               const Eigen::Isometry3d& X_WO,
                               std::uint64_t seed);

/// Renders the swing gripper's camera in the true scene, refits the target
/// member of `model` (which `replanner` plans on; it says what each step
/// means to grasp) and re-plans the approach. `truth` is read only to record
/// the offsets against it.
class Looker {
 public:
  Looker(sim::World& world, const models::Truss& truth, models::Truss* model,
         StepReplanner* replanner, const LookOptions& options,
         const models::ClimbotParams& params);

  /// The before_approach hook: "looked: ...; re-planned: ..." or why not.
  std::string operator()(size_t index, sim::World& world,
                         sim::ExecutionStep* rest);

  /// The weld hook (StepReplanner::OnWeld): ModelClosedGrasp on the model
  /// with LookOptions::cloud, the radius that of the true member the
  /// gripper holds in `world`.
  WeldFact Welded(const sim::World& world, const ClosedGrasp& grasp);

  const std::vector<LookRecord>& records() const { return records_; }
  /// The looks of the replanner's look steps (StepReplanner::LookFurther).
  const std::vector<SearchLookRecord>& further() const { return further_; }
  const std::vector<WeldRecord>& welds() const { return welds_; }

 private:
  // the frames' points, each with its axial σ
  tem::WeightedPoints Look(size_t index, sim::World& world, int swing,
                           LookRecord* record);
  // a look step's look toward the goal: the members it shows and the
  // model lacks are added
  std::string LookFurther(size_t index, sim::World& world, int swing);
  // *moved: how far it moved the axis at s (m), 0 when not refitted
  std::string Refit(size_t target, double s, const tem::WeightedPoints& seen,
                    LookRecord* record, double* moved);
  // the linkers at the ends of members `changed`, from the look's and the
  // scan's points; clipped clear of the robot at joints q
  void UpdateLinkers(const std::vector<size_t>& changed,
                     const tem::WeightedPoints& seen,
                     const models::JointVector& q, LookRecord* record);

  const models::Truss& truth_;
  models::Truss* model_;
  StepReplanner* replanner_;
  const LookOptions& options_;
  models::ClimbotParams params_;
  sensors::Renderer renderer_;
  std::vector<LookRecord> records_;
  std::vector<WeldRecord> welds_;
  std::vector<SearchLookRecord> further_;
};

}  // namespace climb::scenarios::internal
