#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "models/climbot.h"
#include "models/truss.h"

namespace climb::planner {

/// One inverse-kinematics solution of Climbot-5D's I-T-T-T-I chain.
struct IkSolution {
  models::JointVector q{models::JointVector::Zero()};
  /// Branch index 0..3: bit 1 = the T-plane turned by π about the first I
  /// axis (i1 + π), bit 0 = the elbow (t2 < 0).
  int branch{0};
};

/// Residual tolerances of InverseKinematics: a candidate whose forward
/// kinematics misses the target by more is dropped (the 5-DoF chain cannot
/// reach an arbitrary 6-DoF pose).
struct IkTolerance {
  double position{1e-6};  // m
  double rotation{1e-6};  // rad
};

/// Every joint vector q within params.limits (I joints wrapped into their
/// range) with models::ForwardKinematics(params, q) == X_G1G2, up to four
/// branches. Poses outside the chain's reach, or that need a twist the chain
/// does not have, give no solution. At the singularity where the wrist lies on
/// the first I axis and both I axes are aligned, i1 is not determined: one
/// representative per branch is returned (i1 = 0 or π). Throws
/// std::invalid_argument when params.dh does not have the I-T-T-T-I structure
/// (α = 90°, 0, 0, 90°, 0; d only on the I rows; a only on the two links).
std::vector<IkSolution> InverseKinematics(
    const models::ClimbotParams& params, const Eigen::Isometry3d& X_G1G2,
    const IkTolerance& tolerance = IkTolerance{});

/// An IK solution for a grasp on a member.
struct GraspIkSolution {
  models::JointVector q{models::JointVector::Zero()};
  int branch{0};
  /// The grasp angle around the member axis (models::GraspFrame), in (−π, π].
  double angle{0};
  /// True when the gripper's x axis runs b → a (the grasp frame turned by π
  /// about its z; the gripper is symmetric, so it holds the member the same).
  bool flipped{false};
  /// X_WS: pose of the swing gripper's grasp frame in W.
  Eigen::Isometry3d X_WS{Eigen::Isometry3d::Identity()};
};

/// The pose of a gripper that holds `member` at s, angle, possibly flipped.
Eigen::Isometry3d GripperPose(const models::Member& member, double s,
                              double angle, bool flipped);

/// X_G1G2 for a base gripper `base` (1 or 2) at X_WB and the other at X_WS.
Eigen::Isometry3d RelativePose(int base, const Eigen::Isometry3d& X_WB,
                               const Eigen::Isometry3d& X_WS);
/// The pose of the other gripper when `base` is at X_WB and the joints at q.
Eigen::Isometry3d SwingPose(const models::ClimbotParams& params, int base,
                            const Eigen::Isometry3d& X_WB,
                            const models::JointVector& q);

/// All ways for the swing gripper (the one that is not `base`) to grasp
/// `member` at `s` metres from a, while gripper `base` stays at X_WB: the grasp
/// angles the 5-DoF chain can reach there (generically two, with the centre of
/// the swing grasp, its approach axis and the base's I axis in one plane),
/// both jaw orientations and every IK branch within the joint limits. When
/// every angle is reachable (the member's axis lies in such a plane), angles
/// are sampled every `degenerate_angle_step` radians.
std::vector<GraspIkSolution> GraspInverseKinematics(
    const models::ClimbotParams& params, int base,
    const Eigen::Isometry3d& X_WB, const models::Member& member, double s,
    double degenerate_angle_step = M_PI / 12);

/// Wraps an angle into (−π, π].
double WrapAngle(double a);

/// q with each unlimited joint (the I joints turn freely) moved by whole
/// turns to the copy nearest `near`; limited joints unchanged.
models::JointVector NearestTurn(const models::ClimbotParams& params,
                                models::JointVector q,
                                const models::JointVector& near);

}  // namespace climb::planner
