#pragma once
// A cylinder of known radius fitted to a member's points by their shape
// alone (private to tem; initial modelling's fit of members seen from one
// side).

#include <Eigen/Core>
#include <optional>
#include <vector>

namespace climb::tem::internal {

/// A cylinder's axis and the points on its surface.
struct ShapeFit {
  Eigen::Vector3d point;        // on the axis
  Eigen::Vector3d direction;    // unit
  std::vector<size_t> inliers;  // indices into the points fitted, ascending
};

/// The cylinder of radius `radius` that points `p` of one member lie on:
/// the axis along their principal direction, placed by the circle of that
/// radius nearest their cross-section (least squares, Gauss–Newton, from
/// both sides of the arc's chord; the side with more points within `band`
/// wins). The cross-section leaves out the first and last 15% of the
/// points' extent, where a member's linkers are, and the fit is repeated on
/// the points within `band` of the surface until they settle (at most three
/// rounds). None when the points are not elongated (their spread along the
/// principal direction under 3 times that across), the circle does not
/// settle, or fewer than `min_inliers` points lie within `band`.
std::optional<ShapeFit> FitCylinderOfRadius(
    const std::vector<Eigen::Vector3d>& p, double radius, double band,
    size_t min_inliers);

}  // namespace climb::tem::internal
