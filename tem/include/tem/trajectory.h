#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

namespace climb::tem {

/// How far an estimated camera trajectory is from the truth, with the
/// definitions of the TUM RGB-D benchmark (Sturm et al., IROS 2012) so that
/// the figures compare with evaluate_ate.py and evaluate_rpe.py.
struct TrajectoryErrors {
  size_t frames{0};
  /// Absolute trajectory error: |p_true − S · p_est| over the frames (m),
  /// after S, the rigid motion (rotation and translation, no scale) that
  /// minimises its sum of squares (Horn's closed form, as evaluate_ate).
  double ate_rmse{0};
  double ate_mean{0};
  double ate_median{0};
  double ate_max{0};
  Eigen::Isometry3d alignment{Eigen::Isometry3d::Identity()};  // S
  /// Relative pose error per second: the translation of
  /// (Q_i⁻¹ Q_j)⁻¹ (P_i⁻¹ P_j) for every frame i and the first frame j at
  /// least 1 s later (evaluate_rpe --fixed_delta --delta 1 --delta_unit s),
  /// root mean square (m). Empty, with the reason, when the trajectory is
  /// shorter than 1 s.
  std::optional<double> rpe_per_second;
  size_t rpe_second_pairs{0};
  /// Relative pose error per metre: the same error for every frame i and
  /// the first frame j at least 1 m of true path later, divided by the path
  /// between them, root mean square (m per m: drift as a fraction of the
  /// distance travelled). Empty, with the reason, when the path is shorter
  /// than 1 m.
  std::optional<double> rpe_per_metre;
  size_t rpe_metre_pairs{0};
  std::string rpe_per_second_missing, rpe_per_metre_missing;  // the reasons
};

/// Compares `estimate` with `truth`, pose i of each taken at timestamps[i]
/// (s, non-decreasing). Throws std::invalid_argument when the sizes differ
/// or there is no pose.
TrajectoryErrors CompareTrajectories(
    const std::vector<double>& timestamps,
    const std::vector<Eigen::Isometry3d>& estimate,
    const std::vector<Eigen::Isometry3d>& truth);

}  // namespace climb::tem
