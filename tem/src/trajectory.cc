// Trajectory errors as the TUM RGB-D benchmark defines them.
#include "tem/trajectory.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace climb::tem {
namespace {

// the rigid S minimising Σ |q_i − S p_i|² (Eigen's Umeyama without scale:
// Horn's solution); the translation alone for fewer than three points,
// whose rotation is not determined
Eigen::Isometry3d AlignPositions(const std::vector<Eigen::Isometry3d>& est,
                                 const std::vector<Eigen::Isometry3d>& truth) {
  const Eigen::Index n = static_cast<Eigen::Index>(est.size());
  Eigen::Matrix3Xd p(3, n), q(3, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    p.col(i) = est[size_t(i)].translation();
    q.col(i) = truth[size_t(i)].translation();
  }
  Eigen::Isometry3d S = Eigen::Isometry3d::Identity();
  if (n < 3) {
    S.translation() = q.rowwise().mean() - p.rowwise().mean();
    return S;
  }
  S.matrix() = Eigen::umeyama(p, q, false);
  return S;
}

// the translational error of the motion from i to j: evaluate_rpe's
// ominus(ominus(est_j, est_i), ominus(truth_j, truth_i))
double RelativeError(const std::vector<Eigen::Isometry3d>& est,
                     const std::vector<Eigen::Isometry3d>& truth, size_t i,
                     size_t j) {
  const Eigen::Isometry3d e =
      (truth[i].inverse() * truth[j]).inverse() * (est[i].inverse() * est[j]);
  return e.translation().norm();
}

// RMSE of RelativeError over the pairs (i, first j with reach(i, j) ≥ 1),
// each divided by scale(i, j)
template <typename Reach, typename Scale>
std::optional<double> RelativeRmse(const std::vector<Eigen::Isometry3d>& est,
                                   const std::vector<Eigen::Isometry3d>& truth,
                                   Reach reach, Scale scale, size_t* pairs) {
  double sum = 0;
  *pairs = 0;
  size_t j = 0;
  for (size_t i = 0; i < est.size(); ++i) {
    j = std::max(j, i + 1);
    while (j < est.size() && reach(i, j) < 1.0 - 1e-9) ++j;
    if (j >= est.size()) break;
    const double e = RelativeError(est, truth, i, j) / scale(i, j);
    sum += e * e;
    ++*pairs;
  }
  if (*pairs == 0) return std::nullopt;
  return std::sqrt(sum / static_cast<double>(*pairs));
}

}  // namespace

TrajectoryErrors CompareTrajectories(
    const std::vector<double>& timestamps,
    const std::vector<Eigen::Isometry3d>& estimate,
    const std::vector<Eigen::Isometry3d>& truth) {
  if (estimate.empty() || estimate.size() != truth.size() ||
      timestamps.size() != truth.size()) {
    throw std::invalid_argument(fmt::format(
        "CompareTrajectories: {} estimated poses, {} true poses and {} "
        "timestamps; expected the same non-zero number",
        estimate.size(), truth.size(), timestamps.size()));
  }
  TrajectoryErrors r;
  r.frames = truth.size();
  r.alignment = AlignPositions(estimate, truth);
  std::vector<double> errors;
  for (size_t i = 0; i < truth.size(); ++i) {
    errors.push_back(
        (truth[i].translation() - r.alignment * estimate[i].translation())
            .norm());
  }
  double sum = 0, squares = 0;
  for (double e : errors) {
    sum += e;
    squares += e * e;
  }
  const double n = static_cast<double>(errors.size());
  r.ate_rmse = std::sqrt(squares / n);
  r.ate_mean = sum / n;
  r.ate_max = *std::max_element(errors.begin(), errors.end());
  std::sort(errors.begin(), errors.end());
  const size_t m = errors.size();
  r.ate_median =
      m % 2 ? errors[m / 2] : 0.5 * (errors[m / 2 - 1] + errors[m / 2]);

  // the true path length up to each frame
  std::vector<double> path(truth.size(), 0.0);
  for (size_t i = 1; i < truth.size(); ++i) {
    path[i] = path[i - 1] +
              (truth[i].translation() - truth[i - 1].translation()).norm();
  }
  r.rpe_per_second = RelativeRmse(
      estimate, truth,
      [&](size_t i, size_t j) { return timestamps[j] - timestamps[i]; },
      [](size_t, size_t) { return 1.0; }, &r.rpe_second_pairs);
  if (!r.rpe_per_second) {
    r.rpe_per_second_missing =
        fmt::format("the trajectory lasts {:.3f} s, less than 1 s",
                    timestamps.back() - timestamps.front());
  }
  r.rpe_per_metre = RelativeRmse(
      estimate, truth, [&](size_t i, size_t j) { return path[j] - path[i]; },
      [&](size_t i, size_t j) { return path[j] - path[i]; },
      &r.rpe_metre_pairs);
  if (!r.rpe_per_metre) {
    r.rpe_per_metre_missing = fmt::format(
        "the true path is {:.3f} m long, less than 1 m", path.back());
  }
  return r;
}

}  // namespace climb::tem
