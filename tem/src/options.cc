// Validation of the tem stages' options (no PCL here).
#include <fmt/format.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "models/check.h"
#include "tem/evaluation.h"
#include "tem/mapping.h"
#include "tem/modelling.h"

namespace climb::tem {
namespace {

using models::RequireField;

bool Finite(double v) { return std::isfinite(v); }

}  // namespace

std::string ToString(PoseSource source) {
  switch (source) {
    case PoseSource::kTruth:
      return "truth";
    case PoseSource::kOdometry:
      return "odometry";
    case PoseSource::kEstimated:
      return "estimated";
  }
  return "?";
}

PoseSource PoseSourceFromString(const std::string& name) {
  if (name == "truth") return PoseSource::kTruth;
  if (name == "odometry") return PoseSource::kOdometry;
  if (name == "estimated") return PoseSource::kEstimated;
  throw std::invalid_argument(
      "poses = '" + name +
      "' is not allowed; expected truth, odometry or estimated");
}

std::string ToString(Fusion fusion) {
  return fusion == Fusion::kVoxel ? "voxel" : "tsdf";
}

Fusion FusionFromString(const std::string& name) {
  if (name == "voxel") return Fusion::kVoxel;
  if (name == "tsdf") return Fusion::kTsdf;
  throw std::invalid_argument("fusion = '" + name +
                              "' is not allowed; expected voxel or tsdf");
}

void MappingOptions::Validate() const {
  const std::string s = "mapping";
  RequireField(Finite(leaf) && leaf >= 0.0005 && leaf <= 0.5, s, "leaf", leaf,
               "0.0005 <= leaf <= 0.5 (m)");
  RequireField(Finite(min_range) && min_range >= 0, s, "min_range", min_range,
               "min_range >= 0 (m)");
  RequireField(Finite(max_range) && max_range > min_range, s, "max_range",
               max_range,
               fmt::format("max_range > min_range = {} (m)", min_range));
  RequireField(outlier_neighbours >= 0 && outlier_neighbours <= 1000, s,
               "outlier_neighbours", outlier_neighbours,
               "0 (off) <= outlier_neighbours <= 1000");
  RequireField(Finite(outlier_stddev) && outlier_stddev > 0, s,
               "outlier_stddev", outlier_stddev, "outlier_stddev > 0");
  RequireField(Finite(drift.translation_per_metre) &&
                   drift.translation_per_metre >= 0 &&
                   drift.translation_per_metre <= 1,
               s, "drift.translation_per_metre", drift.translation_per_metre,
               "0 <= translation_per_metre <= 1");
  RequireField(Finite(drift.rotation_per_metre) &&
                   drift.rotation_per_metre >= 0 &&
                   drift.rotation_per_metre <= 1,
               s, "drift.rotation_per_metre", drift.rotation_per_metre,
               "0 <= rotation_per_metre <= 1 (rad/m)");
  RequireField(Finite(drift.rotation_per_radian) &&
                   drift.rotation_per_radian >= 0 &&
                   drift.rotation_per_radian <= 1,
               s, "drift.rotation_per_radian", drift.rotation_per_radian,
               "0 <= rotation_per_radian <= 1");
  RequireField(Finite(icp_max_distance) && icp_max_distance > 0, s,
               "icp_max_distance", icp_max_distance,
               "icp_max_distance > 0 (m)");
  RequireField(icp_iterations >= 1 && icp_iterations <= 1000, s,
               "icp_iterations", icp_iterations, "1 <= icp_iterations <= 1000");
  RequireField(Finite(icp_leaf) && icp_leaf >= leaf && icp_leaf <= 0.5, s,
               "icp_leaf", icp_leaf,
               fmt::format("leaf = {} <= icp_leaf <= 0.5 (m)", leaf));
  RequireField(
      Finite(tsdf_truncation) &&
          (fusion != Fusion::kTsdf || tsdf_truncation >= 2 * leaf) &&
          tsdf_truncation <= 0.5,
      s, "tsdf_truncation", tsdf_truncation,
      fmt::format("2 leaf = {} <= tsdf_truncation <= 0.5 (m)", 2 * leaf));
  RequireField(!(icp && fusion == Fusion::kTsdf), s, "icp", "true",
               "false with fusion: tsdf (ICP registers each frame to the "
               "voxel map; set fusion: voxel)");
  RequireField(!(icp && poses == PoseSource::kEstimated), s, "icp", "true",
               "false with poses: estimated (the images register the frames "
               "already; set icp: false)");
  RequireField(odometry_window >= 1 && odometry_window <= 20, s,
               "odometry_window", odometry_window,
               "1 <= odometry_window <= 20 (previous frames)");
  RequireField(Finite(odometry_depth_diff) && odometry_depth_diff > 0 &&
                   odometry_depth_diff <= 0.5,
               s, "odometry_depth_diff", odometry_depth_diff,
               "0 < odometry_depth_diff <= 0.5 (m)");
  RequireField(keyframe_interval >= 1, s, "keyframe_interval",
               keyframe_interval, "keyframe_interval >= 1 (frames)");
  RequireField(Finite(loop_distance) && loop_distance >= 0, s, "loop_distance",
               loop_distance, "loop_distance >= 0 (m; 0 = no loop closure)");
  RequireField(Finite(loop_angle) && loop_angle >= 0 && loop_angle <= M_PI, s,
               "loop_angle", loop_angle, "0 <= loop_angle <= pi (rad)");
  RequireField(refinement_rounds >= 0 && refinement_rounds <= 10, s,
               "refinement_rounds", refinement_rounds,
               "0 <= refinement_rounds <= 10 (0 = no frame-to-model "
               "refinement)");
  RequireField(Finite(refinement_leaf) && refinement_leaf >= 0.001 &&
                   refinement_leaf <= 0.1,
               s, "refinement_leaf", refinement_leaf,
               "0.001 <= refinement_leaf <= 0.1 (m)");
  RequireField(Finite(refinement_distance) && refinement_distance > 0 &&
                   refinement_distance <= 0.5,
               s, "refinement_distance", refinement_distance,
               "0 < refinement_distance <= 0.5 (m)");
}

InitialOptions InitialOptions::CloseView() {
  InitialOptions o;
  o.leaf = 0.005;
  o.max_planes = 0;
  o.smoothing_radius = 0;
  o.cylinder_threshold = 0.004;
  o.cylinder_cluster_tolerance = 0.01;  // two leaves, as 0.02 is at 1 cm
  o.min_run_length = 0.1;
  return o;
}

void InitialOptions::Validate() const {
  const std::string s = "initial";
  RequireField(Finite(plane_threshold) && plane_threshold > 0, s,
               "plane_threshold", plane_threshold, "plane_threshold > 0 (m)");
  RequireField(
      Finite(plane_min_fill) && plane_min_fill >= 0 && plane_min_fill <= 1, s,
      "plane_min_fill", plane_min_fill, "0 <= plane_min_fill <= 1");
  RequireField(plane_iterations >= 1, s, "plane_iterations", plane_iterations,
               "plane_iterations >= 1");
  RequireField(
      Finite(plane_min_share) && plane_min_share > 0 && plane_min_share <= 1, s,
      "plane_min_share", plane_min_share, "0 < plane_min_share <= 1");
  RequireField(max_planes >= 0 && max_planes <= 100, s, "max_planes",
               max_planes, "0 <= max_planes <= 100");
  RequireField(Finite(smoothing_radius) &&
                   (smoothing_radius == 0 ||
                    (smoothing_radius >= 0.005 && smoothing_radius <= 0.2)),
               s, "smoothing_radius", smoothing_radius,
               "0 (off) or 0.005 <= smoothing_radius <= 0.2 (m)");
  RequireField(normal_neighbours >= 3 && normal_neighbours <= 1000, s,
               "normal_neighbours", normal_neighbours,
               "3 <= normal_neighbours <= 1000");
  RequireField(Finite(cylinder_threshold) && cylinder_threshold > 0, s,
               "cylinder_threshold", cylinder_threshold,
               "cylinder_threshold > 0 (m)");
  RequireField(Finite(cylinder_normal_weight) && cylinder_normal_weight >= 0 &&
                   cylinder_normal_weight <= 1,
               s, "cylinder_normal_weight", cylinder_normal_weight,
               "0 <= cylinder_normal_weight <= 1");
  RequireField(cylinder_iterations >= 1, s, "cylinder_iterations",
               cylinder_iterations, "cylinder_iterations >= 1");
  RequireField(cylinder_final_iterations >= 0, s, "cylinder_final_iterations",
               cylinder_final_iterations,
               "cylinder_final_iterations >= 0 (0 = no final run)");
  RequireField(
      Finite(cylinder_cluster_tolerance) && cylinder_cluster_tolerance >= 0, s,
      "cylinder_cluster_tolerance", cylinder_cluster_tolerance,
      "cylinder_cluster_tolerance >= 0 (m; 0 = no cluster fits)");
  RequireField(Finite(radius_min) && radius_min > 0, s, "radius_min",
               radius_min, "radius_min > 0 (m)");
  RequireField(Finite(radius_max) && radius_max > radius_min, s, "radius_max",
               radius_max,
               fmt::format("radius_max > radius_min = {} (m)", radius_min));
  RequireField(min_cylinder_points >= 3, s, "min_cylinder_points",
               min_cylinder_points, "min_cylinder_points >= 3");
  RequireField(max_cylinders >= 0 && max_cylinders <= 10000, s, "max_cylinders",
               max_cylinders, "0 <= max_cylinders <= 10000");
  RequireField(max_rejected >= 1, s, "max_rejected", max_rejected,
               "max_rejected >= 1");
  RequireField(Finite(leaf) && leaf >= 0 && leaf <= 0.5, s, "leaf", leaf,
               "0 (off) <= leaf <= 0.5 (m)");
  RequireField(Finite(run_bin) && run_bin > 0, s, "run_bin", run_bin,
               "run_bin > 0 (m)");
  RequireField(Finite(run_density) && run_density >= 0 && run_density <= 1, s,
               "run_density", run_density, "0 <= run_density <= 1");
  RequireField(Finite(run_gap) && run_gap > 0, s, "run_gap", run_gap,
               "run_gap > 0 (m)");
  RequireField(Finite(min_run_length) && min_run_length >= 0, s,
               "min_run_length", min_run_length, "min_run_length >= 0 (m)");
  RequireField(min_run_points >= 2, s, "min_run_points", min_run_points,
               "min_run_points >= 2");
}

void TemOptions::Validate() const {
  const std::string s = "tem";
  RequireField(Finite(lambda) && lambda > 1 && lambda <= 20, s, "lambda",
               lambda, "1 < lambda <= 20 (Eq. 2)");
  RequireField(Finite(epsilon) && epsilon > 0 && epsilon <= 1, s, "epsilon",
               epsilon, "0 < epsilon <= 1");
  RequireField(Finite(min_gap) && min_gap > 0, s, "min_gap", min_gap,
               "min_gap > 0 (m)");
  RequireField(Finite(box_margin) && box_margin >= 0, s, "box_margin",
               box_margin, "box_margin >= 0 (m)");
  RequireField(Finite(surface_tolerance) && surface_tolerance > 0, s,
               "surface_tolerance", surface_tolerance,
               "surface_tolerance > 0 (m)");
  RequireField(Finite(normal_tolerance) && normal_tolerance > 0 &&
                   normal_tolerance <= M_PI / 2,
               s, "normal_tolerance", normal_tolerance,
               "0 < normal_tolerance <= pi/2 (rad)");
  RequireField(Finite(density_bin) && density_bin > 0, s, "density_bin",
               density_bin, "density_bin > 0 (m)");
  RequireField(Finite(min_density) && min_density >= 0 && min_density <= 1, s,
               "min_density", min_density, "0 <= min_density <= 1");
  RequireField(max_slides >= 0 && max_slides <= 10000, s, "max_slides",
               max_slides, "0 <= max_slides <= 10000");
  RequireField(Finite(merge_distance) && merge_distance >= 0, s,
               "merge_distance", merge_distance, "merge_distance >= 0 (m)");
  RequireField(Finite(merge_gap) && merge_gap >= 0, s, "merge_gap", merge_gap,
               "merge_gap >= 0 (m)");
  RequireField(Finite(bridge_gap) && bridge_gap >= 0 && bridge_gap <= 10, s,
               "bridge_gap", bridge_gap, "0 <= bridge_gap <= 10 (m)");
  RequireField(Finite(bridge_margin) && bridge_margin >= 0, s, "bridge_margin",
               bridge_margin, "bridge_margin >= 0 (m)");
  RequireField(Finite(joint_reach) && joint_reach >= 0 && joint_reach <= 10, s,
               "joint_reach", joint_reach, "0 (off) <= joint_reach <= 10 (m)");
  RequireField(
      Finite(split_distance) && split_distance >= 0 && split_distance <= 1, s,
      "split_distance", split_distance, "0 (off) <= split_distance <= 1 (m)");

  RequireField(refit_iterations >= 0 && refit_iterations <= 10, s,
               "refit_iterations", refit_iterations,
               "0 <= refit_iterations <= 10");
  RequireField(Finite(refit_band) && refit_band > 0, s, "refit_band",
               refit_band, "refit_band > 0 (m)");
  RequireField(Finite(refit_max_radius_change) && refit_max_radius_change >= 0,
               s, "refit_max_radius_change", refit_max_radius_change,
               "refit_max_radius_change >= 0 (m)");
  RequireField(
      Finite(refit_min_arc) && refit_min_arc >= 0 && refit_min_arc <= 2 * M_PI,
      s, "refit_min_arc", refit_min_arc, "0 <= refit_min_arc <= 2 pi (rad)");
  RequireField(Finite(refit_max_tilt) && refit_max_tilt > 0 &&
                   refit_max_tilt <= M_PI / 2,
               s, "refit_max_tilt", refit_max_tilt,
               "0 < refit_max_tilt <= pi/2 (rad)");
}

void EvaluationOptions::Validate() const {
  const std::string s = "evaluation";
  RequireField(Finite(max_angle) && max_angle > 0 && max_angle <= M_PI / 2, s,
               "max_angle", max_angle, "0 < max_angle <= pi/2 (rad)");
  RequireField(Finite(max_distance) && max_distance > 0, s, "max_distance",
               max_distance, "max_distance > 0 (m)");
  RequireField(Finite(min_coverage) && min_coverage > 0 && min_coverage <= 1, s,
               "min_coverage", min_coverage, "0 < min_coverage <= 1");
  RequireField(Finite(visible_distance) && visible_distance >= 0, s,
               "visible_distance", visible_distance,
               "visible_distance >= 0 (m)");
  RequireField(min_visible_points >= 1, s, "min_visible_points",
               min_visible_points, "min_visible_points >= 1");
  RequireField(Finite(visible_end_margin) && visible_end_margin >= 0, s,
               "visible_end_margin", visible_end_margin,
               "visible_end_margin >= 0 (m)");
}

}  // namespace climb::tem
