#pragma once

#include <optional>
#include <string>
#include <vector>

#include "models/truss.h"
#include "tem/point_cloud.h"

namespace climb::tem {

struct EvaluationOptions {
  double max_angle{0.1745};       // rad (10°): axes further apart never match
  double max_distance{0.05};      // m: modelled midpoint to the true axis
  double min_coverage{0.5};       // a modelled member covering this share of
                                  // two true members has merged them
  double visible_distance{0.01};  // m beyond the radius: a point on a member
  int min_visible_points{30};     // points that make a true member visible
  // m at each end where points do not count: there the linker's faces and
  // the other members of the joint come within reach of the axis, so a
  // member whose own surface was never seen would otherwise count as
  // visible (a quarter of the length for members shorter than 4 × this)
  double visible_end_margin{0.1};

  /// Throws std::invalid_argument naming the field, value and allowed range.
  void Validate() const;
};

/// The paper's errors of the modelled member matched to a true member.
struct MatchErrors {
  double model_length{0};           // m
  double length_error{0};           // |L_model − L_true|, m
  double relative_length_error{0};  // length_error / L_true
  double midpoint_distance{0};      // m
  double axis_angle{0};             // rad
  double radius_error{0};           // |r_model − r_true|, m
  /// distance of the true midpoint from the modelled axis line, m: how far
  /// a grasp planned on the model lands from the true axis there
  double axis_offset{0};
};

/// One true member and what the model made of it.
struct MemberError {
  std::string true_id;
  bool visible{true};
  std::vector<std::string> matched;  // modelled ids, longest first
  double true_length{0};
  /// the errors of the longest matched piece; none when no modelled member
  /// matches it (a member that is not there has no error, not an error of
  /// 0), and then errors_null_reason says why
  std::optional<MatchErrors> errors;
  std::string errors_null_reason;
};

/// The means of MatchErrors over the matched true members, and the largest
/// axis offset.
struct ErrorMeans {
  double mean_length_error{0};           // m
  double mean_relative_length_error{0};  // of L_true
  double mean_midpoint_distance{0};      // m
  double mean_axis_angle{0};             // rad
  double mean_radius_error{0};           // m
  double mean_axis_offset{0};            // m
  double max_axis_offset{0};             // m
};

/// The paper's metrics of a model. A metric with nothing to measure (a
/// ratio over zero members, a mean over no match) is absent, and its
/// *_null_reason says why: "recall 100%" for a cloud in which no member is
/// visible would be a lie.
struct Evaluation {
  std::vector<MemberError> members;  // one per true member, in truth order
  size_t true_members{0};
  size_t visible_members{0};
  size_t found{0};  // visible true members with a match
  size_t model_members{0};
  size_t real{0};    // modelled members that match a true one
  size_t split{0};   // true members matched by several pieces
  size_t merged{0};  // modelled members covering several true ones
  /// found / visible_members; none when no true member is visible
  std::optional<double> recall;
  std::string recall_null_reason;
  /// real / model_members; none when the model has no members
  std::optional<double> precision;
  std::string precision_null_reason;
  std::vector<std::string> unmatched;  // modelled ids that match nothing
  /// none when no true member was matched
  std::optional<ErrorMeans> means;
  std::string means_null_reason;
};

/// Matches `model` to `truth` and computes the paper's metrics. A true
/// member is visible when `cloud` (if given) has min_visible_points points
/// within radius + visible_distance of its axis, away from its ends by
/// visible_end_margin; without a cloud every true member counts as visible.
Evaluation Evaluate(const models::Truss& truth,
                    const std::vector<models::Member>& model,
                    const PointCloud* cloud, const EvaluationOptions& options);

/// How far a cloud lies from the true surfaces: each point's distance to
/// the nearest of the members' cylinders (side and end discs), the linkers
/// (box or sphere) and the ground plane.
struct SurfaceDistances {
  size_t points{0};
  double median{0};  // m, over every point
  double p90{0};
  /// The same over the points whose nearest surface is a member or a
  /// linker (the truss, without the ground); empty when there is none.
  size_t truss_points{0};
  std::optional<double> truss_median, truss_p90;
};

/// The unsigned distance from p to the surface of `member`, a solid cylinder.
double CylinderSurfaceDistance(const Eigen::Vector3d& p,
                               const models::Member& member);
/// The unsigned distance from p to the surface of `linker`.
double LinkerSurfaceDistance(const Eigen::Vector3d& p,
                             const models::Linker& linker);
/// Throws std::invalid_argument for an empty cloud.
SurfaceDistances CloudSurfaceDistances(const models::Truss& truth,
                                       const PointCloud& cloud);

}  // namespace climb::tem
