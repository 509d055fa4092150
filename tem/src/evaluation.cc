// Evaluation of a modelled truss against ground truth (the paper's errors).
#include "tem/evaluation.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace climb::tem {
namespace {

double AxisAngle(const models::Member& p, const models::Member& q) {
  const double c = std::abs(p.Direction().dot(q.Direction()));
  return std::acos(std::min(1.0, c));
}

Eigen::Vector3d Midpoint(const models::Member& m) { return 0.5 * (m.a + m.b); }

// the share of the true member's axis (21 samples) within max_distance of
// the modelled member's axis segment
double Coverage(const models::Member& model, const models::Member& truth,
                double max_distance) {
  constexpr int kSamples = 21;
  int near = 0;
  for (int k = 0; k < kSamples; ++k) {
    const Eigen::Vector3d p =
        truth.a + (truth.b - truth.a) * (k / double(kSamples - 1));
    near += models::DistanceToAxis(p, model) <= max_distance ? 1 : 0;
  }
  return near / double(kSamples);
}

bool Visible(const models::Member& m, const PointCloud& cloud,
             const EvaluationOptions& o) {
  const double reach = m.radius + o.visible_distance;
  const Eigen::Vector3d u = m.Direction();
  const double length = m.Length();
  const double margin = std::min(o.visible_end_margin, 0.25 * length);
  int count = 0;
  for (const Eigen::Vector3f& q : cloud.points) {
    const Eigen::Vector3d d = q.cast<double>() - m.a;
    const double s = d.dot(u);
    if (s < margin || s > length - margin) continue;
    if ((d - s * u).squaredNorm() <= reach * reach &&
        ++count >= o.min_visible_points) {
      return true;
    }
  }
  return false;
}

// the index of the true member that modelled member m matches: the one
// within max_angle whose axis is nearest m's midpoint, within max_distance
// (the later one on a tie); −1 when none is
int MatchOf(const models::Member& m, const models::Truss& truth,
            const EvaluationOptions& options) {
  int match = -1;
  double best = options.max_distance;
  for (size_t t = 0; t < truth.members.size(); ++t) {
    if (AxisAngle(m, truth.members[t]) > options.max_angle) continue;
    const double d = models::DistanceToAxis(Midpoint(m), truth.members[t]);
    if (d <= best) {
      best = d;
      match = static_cast<int>(t);
    }
  }
  return match;
}

// merged: true when modelled member m lies along several true members
// (within max_angle of each and covering min_coverage of their axes)
bool MergesSeveral(const models::Member& m, const models::Truss& truth,
                   const EvaluationOptions& options) {
  int covered = 0;
  for (const models::Member& t : truth.members) {
    covered +=
        AxisAngle(m, t) <= options.max_angle &&
                Coverage(m, t, options.max_distance) >= options.min_coverage
            ? 1
            : 0;
  }
  return covered >= 2;
}

// the modelled members matched to true member t, longest first (stable:
// equal lengths keep the model's order)
std::vector<size_t> PiecesOf(size_t t, const std::vector<int>& match,
                             const std::vector<models::Member>& model) {
  std::vector<size_t> pieces;
  for (size_t k = 0; k < model.size(); ++k) {
    if (match[k] == static_cast<int>(t)) pieces.push_back(k);
  }
  std::stable_sort(pieces.begin(), pieces.end(), [&](size_t p, size_t q) {
    return model[p].Length() > model[q].Length();
  });
  return pieces;
}

// the errors of modelled member mm against true member tm
MatchErrors MeasureErrors(const models::Member& mm, const models::Member& tm) {
  MatchErrors e;
  e.model_length = mm.Length();
  e.length_error = std::abs(e.model_length - tm.Length());
  e.relative_length_error = e.length_error / tm.Length();
  e.midpoint_distance = (Midpoint(mm) - Midpoint(tm)).norm();
  e.axis_angle = AxisAngle(mm, tm);
  e.radius_error = std::abs(mm.radius - tm.radius);
  // the modelled axis's distance from the true one, at the true member's
  // midpoint: what a grasp there misses by
  const Eigen::Vector3d u = mm.Direction();
  const Eigen::Vector3d d = Midpoint(tm) - mm.a;
  e.axis_offset = (d - d.dot(u) * u).norm();
  return e;
}

// the means over the true members that have errors (none when none has)
std::optional<ErrorMeans> MeansOf(const std::vector<MemberError>& members) {
  ErrorMeans m;
  size_t n = 0;
  for (const MemberError& member : members) {
    if (!member.errors) continue;
    const MatchErrors& e = *member.errors;
    m.mean_length_error += e.length_error;
    m.mean_relative_length_error += e.relative_length_error;
    m.mean_midpoint_distance += e.midpoint_distance;
    m.mean_axis_angle += e.axis_angle;
    m.mean_radius_error += e.radius_error;
    m.mean_axis_offset += e.axis_offset;
    m.max_axis_offset = std::max(m.max_axis_offset, e.axis_offset);
    ++n;
  }
  if (n == 0) return std::nullopt;
  const double count = static_cast<double>(n);
  m.mean_length_error /= count;
  m.mean_relative_length_error /= count;
  m.mean_midpoint_distance /= count;
  m.mean_axis_angle /= count;
  m.mean_radius_error /= count;
  m.mean_axis_offset /= count;
  return m;
}

// recall, precision and the means, each with why it is absent when it is
void SetRatios(const models::Truss& truth, const PointCloud* cloud,
               const EvaluationOptions& o, Evaluation* ev) {
  if (ev->visible_members > 0) {
    ev->recall = double(ev->found) / double(ev->visible_members);
  } else if (ev->true_members == 0) {
    ev->recall_null_reason = "the truth has no members";
  } else {
    // only a cloud can hide members (without one, every member is visible)
    ev->recall_null_reason = fmt::format(
        "no true member is visible in the cloud: none has {} points within "
        "{:.0f} mm of its surface, away from its ends by {:.0f} mm{}",
        o.min_visible_points, 1e3 * o.visible_distance,
        1e3 * o.visible_end_margin,
        cloud && cloud->points.empty() ? "; the cloud is empty" : "");
  }
  if (ev->model_members > 0) {
    ev->precision = double(ev->real) / double(ev->model_members);
  } else {
    ev->precision_null_reason = "the model has no members";
  }
  ev->means = MeansOf(ev->members);
  if (ev->means) return;
  if (ev->model_members == 0) {
    ev->means_null_reason =
        "no true member was matched: the model has no members";
  } else if (truth.members.empty()) {
    ev->means_null_reason =
        "no true member was matched: the truth has no members";
  } else {
    ev->means_null_reason = fmt::format(
        "no true member was matched: no modelled member is within {:.1f} deg "
        "and {:.0f} mm of a true axis",
        o.max_angle * 180 / M_PI, 1e3 * o.max_distance);
  }
}

}  // namespace

Evaluation Evaluate(const models::Truss& truth,
                    const std::vector<models::Member>& model,
                    const PointCloud* cloud, const EvaluationOptions& options) {
  options.Validate();
  Evaluation ev;
  ev.true_members = truth.members.size();
  ev.model_members = model.size();

  // each modelled member matches the nearest true member within the angle
  // and midpoint-to-axis limits
  std::vector<int> match(model.size(), -1);
  for (size_t k = 0; k < model.size(); ++k) {
    match[k] = MatchOf(model[k], truth, options);
    if (match[k] < 0) {
      ev.unmatched.push_back(model[k].id);
    } else {
      ++ev.real;
    }
    ev.merged += MergesSeveral(model[k], truth, options) ? 1 : 0;
  }

  // each true member's errors against its longest matched piece
  for (size_t t = 0; t < truth.members.size(); ++t) {
    const models::Member& tm = truth.members[t];
    MemberError e;
    e.true_id = tm.id;
    e.true_length = tm.Length();
    e.visible = cloud == nullptr || Visible(tm, *cloud, options);
    const std::vector<size_t> pieces = PiecesOf(t, match, model);
    for (size_t k : pieces) e.matched.push_back(model[k].id);
    ev.visible_members += e.visible ? 1 : 0;
    if (!pieces.empty()) {
      // a member with no visible surface that is still found counts too
      ev.found += e.visible ? 1 : 0;
      ev.split += pieces.size() > 1 ? 1 : 0;
      e.errors = MeasureErrors(model[pieces.front()], tm);
    } else {
      e.errors_null_reason = e.visible ? "no modelled member matches it"
                                       : "no modelled member matches it (it "
                                         "is not visible in the cloud)";
    }
    ev.members.push_back(e);
  }
  SetRatios(truth, cloud, options, &ev);
  return ev;
}

double CylinderSurfaceDistance(const Eigen::Vector3d& p,
                               const models::Member& member) {
  const double length = member.Length();
  const Eigen::Vector3d u = member.Direction();
  const double s = (p - member.a).dot(u);
  const double rho = (p - member.a - s * u).norm();
  // > 0 past an end disc; inside, minus the distance to the nearer disc
  const double beyond = std::max(-s, s - length);
  const double radial = rho - member.radius;  // > 0 outside the side
  if (beyond <= 0 && radial <= 0) return std::min(-radial, -beyond);
  if (beyond <= 0) return radial;
  if (radial <= 0) return beyond;
  return std::hypot(beyond, radial);
}

double LinkerSurfaceDistance(const Eigen::Vector3d& p,
                             const models::Linker& linker) {
  const Eigen::Vector3d d = p - linker.position;
  if (linker.shape == models::LinkerShape::kSphere)
    return std::abs(d.norm() - linker.size.x());
  const Eigen::Vector3d q = d.cwiseAbs() - linker.size;  // > 0 outside a face
  const double outside = q.cwiseMax(0.0).norm();
  return outside > 0 ? outside : -q.maxCoeff();
}

SurfaceDistances CloudSurfaceDistances(const models::Truss& truth,
                                       const PointCloud& cloud) {
  if (cloud.empty())
    throw std::invalid_argument("CloudSurfaceDistances: the cloud is empty");
  std::vector<double> all, truss;
  all.reserve(cloud.size());
  for (const Eigen::Vector3f& q : cloud.points) {
    const Eigen::Vector3d p = q.cast<double>();
    double nearest = std::numeric_limits<double>::infinity();
    for (const models::Member& m : truth.members)
      nearest = std::min(nearest, CylinderSurfaceDistance(p, m));
    for (const models::Linker& l : truth.linkers)
      nearest = std::min(nearest, LinkerSurfaceDistance(p, l));
    const double ground = std::abs(p.z() - truth.ground_height);
    if (nearest < ground) truss.push_back(nearest);
    all.push_back(std::min(nearest, ground));
  }
  // the value below which a share of the sorted values lies
  const auto quantile = [](std::vector<double>& v, double share) {
    const size_t k = std::min(v.size() - 1, size_t(share * double(v.size())));
    std::nth_element(v.begin(), v.begin() + long(k), v.end());
    return v[k];
  };
  SurfaceDistances r;
  r.points = all.size();
  r.median = quantile(all, 0.5);
  r.p90 = quantile(all, 0.9);
  r.truss_points = truss.size();
  if (!truss.empty()) {
    r.truss_median = quantile(truss, 0.5);
    r.truss_p90 = quantile(truss, 0.9);
  }
  return r;
}

}  // namespace climb::tem
