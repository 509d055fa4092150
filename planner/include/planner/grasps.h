#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "models/climbot.h"
#include "models/truss.h"

namespace climb::planner {

/// A gripper holding a member: `s` metres from the member's end a along a → b
/// and `angle` radians around its axis (models::GraspFrame).
struct Grasp {
  int gripper{1};
  std::string member;
  double s{0};
  double angle{0};
};

struct GraspOptions {
  /// Distance between candidate positions along a member (m).
  double spacing{0.10};
  /// Minimum distance from a candidate to either end of its member (m).
  double end_clearance{0.08};
  /// Minimum distance from a candidate to any linker's bounding sphere (m).
  double linker_clearance{0.05};
  /// Minimum distance from a candidate to the surface of any other member
  /// (m); the gripper housing's radius is 0.05 m.
  double member_clearance{0.06};
  /// How far a member's diameter may lie outside the gripper's range and
  /// still be grasped (m). 0 on a true truss. On a modelled one the radius
  /// is a measurement (TEM's errors on 44 mm rungs here: up to ~5 mm), and
  /// the jaws meet the real pole: execution checks the true diameter.
  double diameter_margin{0.0};
  /// Resolution of the table of reachable orientations around the axis (rad).
  double angle_step{M_PI / 12};
  /// The gripper and I module, for the orientation table: a cylinder of this
  /// radius from `body_start` to `body_end` metres along the approach axis
  /// must stay clear of other members, linkers and the ground.
  double body_radius{0.05};
  double body_start{0.07};
  double body_end{0.34};

  /// Throws std::invalid_argument naming the field, value and allowed range.
  void Validate() const;
};

/// A candidate grasp position on a member and the orientations around its
/// axis at which the gripper and its I module are clear of the truss.
struct GraspCandidate {
  size_t member{0};  // index into Truss::members
  std::string member_id;
  double s{0};                                   // m from a
  Eigen::Vector3d p_W{Eigen::Vector3d::Zero()};  // the grasp centre
  /// open[k] for angle k·angle_step − π (k = 0 .. n−1).
  std::vector<bool> open;
  double angle_step{M_PI / 12};

  /// Whether the orientation bin nearest to `angle` is open.
  bool AngleOpen(double angle) const;
};

/// Why a member has no candidates (or "" when it has some).
struct MemberGraspInfo {
  std::string member_id;
  double diameter{0};
  int candidates{0};
  std::string excluded_because;
};

struct GraspCandidates {
  std::vector<GraspCandidate> candidates;
  std::vector<MemberGraspInfo> members;  // one per truss member
};

/// Candidate grasp positions on every member whose diameter lies in the
/// gripper's range [params.min_pole_diameter, params.max_pole_diameter],
/// every options.spacing metres (centred on the member's free length),
/// clear of the member's ends, of linkers and of other members, each with
/// at least one open orientation. Throws std::invalid_argument for bad
/// options.
GraspCandidates FindGraspCandidates(const models::Truss& truss,
                                    const models::ClimbotParams& params,
                                    const GraspOptions& options = {});

/// Whether a grasp point on `member` at `s` keeps the clearances of
/// `options` (ends, linkers, other members) and the member's diameter is in
/// the gripper's range; when not, `why` (if given) says which rule failed.
bool GraspPositionAllowed(const models::Truss& truss, size_t member, double s,
                          const models::ClimbotParams& params,
                          const GraspOptions& options,
                          std::string* why = nullptr);

}  // namespace climb::planner
