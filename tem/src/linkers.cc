// InferLinkers and ModelLinkers: nodes where modelled members meet, sized
// from the cloud's points around them (no PCL here).

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "models/check.h"
#include "tem/modelling.h"

namespace climb::tem {

using models::RequireField;

namespace {

// Union–find over member ends (2 per member: a = 2i, b = 2i + 1).
int Root(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

const Eigen::Vector3d& End(const std::vector<models::Member>& members, int e) {
  const models::Member& m = members[static_cast<size_t>(e / 2)];
  return e % 2 == 0 ? m.a : m.b;
}

// Member ends (2 per member: a = 2i, b = 2i + 1) grouped into nodes: ends of
// different, non-parallel members closer than `join_distance` share one.
// Groups in order of their first end.
std::vector<std::vector<int>> GroupEnds(
    const std::vector<models::Member>& members, double join_distance,
    double max_parallel_angle) {
  const int n = 2 * static_cast<int>(members.size());
  std::vector<int> parent(static_cast<size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      if (i / 2 == j / 2) continue;  // the two ends of one member
      // nearly parallel members meeting end to end are pieces of one
      // member split by a gap (an occlusion), not a junction
      const double cosine =
          std::abs(members[static_cast<size_t>(i / 2)].Direction().dot(
              members[static_cast<size_t>(j / 2)].Direction()));
      if (cosine > std::cos(max_parallel_angle)) continue;
      if ((End(members, i) - End(members, j)).norm() < join_distance)
        parent[Root(parent, i)] = Root(parent, j);
    }
  }
  std::vector<std::vector<int>> groups;
  std::vector<int> group_of(static_cast<size_t>(n), -1);
  for (int i = 0; i < n; ++i) {
    int& g = group_of[static_cast<size_t>(Root(parent, i))];
    if (g < 0) {
      g = static_cast<int>(groups.size());
      groups.emplace_back();
    }
    groups[static_cast<size_t>(g)].push_back(i);
  }
  return groups;
}

// The sphere of a node of two or more ends: at their mean, `inflation`
// times the radius that reaches them all (at least `min_radius`).
models::Linker NodeSphere(const std::vector<models::Member>& members,
                          const std::vector<int>& ends, double min_radius,
                          double inflation) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (int e : ends) centre += End(members, e);
  centre /= static_cast<double>(ends.size());
  // members end on the linker's faces; its corners reach further: a cube
  // whose faces the ends touch has its corners √3 times as far, a sphere no
  // further. 1.5 covers most of a box and keeps the node small
  double reach = 0;
  for (int e : ends) reach = std::max(reach, (End(members, e) - centre).norm());
  const double radius = std::max(min_radius, inflation * reach);
  models::Linker l;
  l.position = centre;
  l.shape = models::LinkerShape::kSphere;
  l.size = Eigen::Vector3d(radius, radius, radius);
  return l;
}

// Whether end e faces the end of another, nearly parallel member on its line
// within `join_distance`: two pieces of one member with a gap between them
// (an occlusion, e.g. by the robot's own gripper), not a member's end.
bool FacesAPiece(const std::vector<models::Member>& members, int e,
                 double join_distance, double max_parallel_angle) {
  const models::Member& m = members[static_cast<size_t>(e / 2)];
  const Eigen::Vector3d& p = End(members, e);
  for (size_t j = 0; j < members.size(); ++j) {
    if (j == static_cast<size_t>(e / 2)) continue;
    const models::Member& o = members[j];
    if (std::abs(o.Direction().dot(m.Direction())) <
        std::cos(max_parallel_angle))
      continue;
    const Eigen::Vector3d u = o.Direction();
    const double off = ((p - o.a) - (p - o.a).dot(u) * u).norm();
    if (off > o.radius + m.radius) continue;
    if ((o.a - p).norm() < join_distance || (o.b - p).norm() < join_distance)
      return true;
  }
  return false;
}

}  // namespace

void LinkerOptions::Validate() const {
  const char* s = "LinkerOptions";
  RequireField(std::isfinite(join_distance) && join_distance > 0, s,
               "join_distance", join_distance, "join_distance > 0 (m)");
  RequireField(std::isfinite(min_radius) && min_radius > 0, s, "min_radius",
               min_radius, "min_radius > 0 (m)");
  RequireField(std::isfinite(max_parallel_angle) && max_parallel_angle >= 0 &&
                   max_parallel_angle <= M_PI / 2,
               s, "max_parallel_angle", max_parallel_angle,
               "0 <= max_parallel_angle <= pi/2 (rad)");
  RequireField(std::isfinite(inflation) && inflation >= 1, s, "inflation",
               inflation, "inflation >= 1");
  RequireField(std::isfinite(search_radius) && search_radius > 0, s,
               "search_radius", search_radius, "search_radius > 0 (m)");
  RequireField(std::isfinite(surface_tolerance) && surface_tolerance >= 0, s,
               "surface_tolerance", surface_tolerance,
               "surface_tolerance >= 0 (m)");
  RequireField(min_points >= 1, s, "min_points", min_points, "min_points >= 1");
  RequireField(std::isfinite(quantile) && quantile > 0 && quantile <= 1, s,
               "quantile", quantile, "0 < quantile <= 1");
  RequireField(std::isfinite(margin) && margin >= 0, s, "margin", margin,
               "margin >= 0 (m)");
  RequireField(std::isfinite(max_radius) && max_radius >= min_radius, s,
               "max_radius", max_radius, "max_radius >= min_radius (m)");
}

std::vector<models::Linker> InferLinkers(
    const std::vector<models::Member>& members, double join_distance,
    double min_radius, double max_parallel_angle, double inflation) {
  std::vector<models::Linker> linkers;
  for (const std::vector<int>& ends :
       GroupEnds(members, join_distance, max_parallel_angle)) {
    if (ends.size() < 2) continue;  // a node needs two members
    linkers.push_back(NodeSphere(members, ends, min_radius, inflation));
    linkers.back().id = "n" + std::to_string(linkers.size() - 1);
  }
  return linkers;
}

std::vector<models::Linker> ModelLinkers(
    const PointCloud& cloud, const std::vector<models::Member>& members,
    const LinkerOptions& options) {
  options.Validate();
  std::vector<models::Linker> linkers;
  for (const std::vector<int>& ends :
       GroupEnds(members, options.join_distance, options.max_parallel_angle)) {
    if (ends.size() == 1 && FacesAPiece(members, ends[0], options.join_distance,
                                        options.max_parallel_angle))
      continue;
    Eigen::Vector3d c0 = Eigen::Vector3d::Zero();
    for (int e : ends) c0 += End(members, e);
    c0 /= static_cast<double>(ends.size());
    // the linker's surface: points near the node on no member's surface
    std::vector<Eigen::Vector3d> points;
    for (const Eigen::Vector3f& pf : cloud.points) {
      const Eigen::Vector3d p = pf.cast<double>();
      if ((p - c0).norm() > options.search_radius) continue;
      bool on_member = false;
      for (const models::Member& m : members) {
        if (models::DistanceToAxis(p, m) <=
            m.radius + options.surface_tolerance) {
          on_member = true;
          break;
        }
      }
      if (!on_member) points.push_back(p);
    }
    std::optional<models::Linker> l;
    if (static_cast<int>(points.size()) >= options.min_points) {
      // a sphere about the points and the ends that holds the given
      // quantile of the points' distances, plus the margin
      Eigen::Vector3d centre = Eigen::Vector3d::Zero();
      for (const Eigen::Vector3d& p : points) centre += p;
      for (int e : ends) centre += End(members, e);
      centre /= static_cast<double>(points.size() + ends.size());
      std::vector<double> d;
      for (const Eigen::Vector3d& p : points) d.push_back((p - centre).norm());
      const size_t k = std::min(
          d.size() - 1, static_cast<size_t>(options.quantile *
                                            static_cast<double>(d.size())));
      std::nth_element(d.begin(), d.begin() + static_cast<long>(k), d.end());
      double radius = d[k] + options.margin;
      for (int e : ends)
        radius = std::max(radius, (End(members, e) - centre).norm());
      l.emplace();
      l->position = centre;
      l->shape = models::LinkerShape::kSphere;
      radius = std::clamp(radius, options.min_radius, options.max_radius);
      l->size = Eigen::Vector3d(radius, radius, radius);
    } else if (ends.size() >= 2) {
      // a junction seen too little to measure: the ends' sphere
      l = NodeSphere(members, ends, options.min_radius, options.inflation);
    }
    if (!l) continue;
    l->id = "n" + std::to_string(linkers.size());
    linkers.push_back(*l);
  }
  return linkers;
}

namespace {

// the radius of a sphere about the linker's position that holds it
double BoundingRadius(const models::Linker& l) {
  return l.shape == models::LinkerShape::kSphere ? l.size.x() : l.size.norm();
}

// the first "n<k>" no linker of `linkers` has
std::string FreeLinkerId(const std::vector<models::Linker>& linkers) {
  for (int k = 0;; ++k) {
    const std::string id = "n" + std::to_string(k);
    if (std::none_of(linkers.begin(), linkers.end(),
                     [&](const models::Linker& l) { return l.id == id; }))
      return id;
  }
}

}  // namespace

LinkerUpdate UpdateLinkers(const PointCloud& points,
                           const std::vector<models::Member>& members,
                           const std::vector<size_t>& changed,
                           const LinkerOptions& options,
                           std::vector<models::Linker>* linkers) {
  std::vector<Eigen::Vector3d> ends;
  for (const size_t i : changed) {
    if (i >= members.size())
      throw std::invalid_argument("UpdateLinkers: changed member index " +
                                  std::to_string(i) +
                                  " is out of range; the model has " +
                                  std::to_string(members.size()) + " members");
    ends.push_back(members[i].a);
    ends.push_back(members[i].b);
  }
  LinkerUpdate update;
  for (models::Linker& measured : ModelLinkers(points, members, options)) {
    // only the nodes of the changed members' ends (a node's centre lies
    // within the search radius of its ends)
    const bool at_changed =
        std::any_of(ends.begin(), ends.end(), [&](const Eigen::Vector3d& e) {
          return (e - measured.position).norm() <= options.search_radius;
        });
    if (!at_changed) continue;
    const double r = BoundingRadius(measured);
    std::vector<size_t> overlapping;
    bool holds_them = true;
    for (size_t k = 0; k < linkers->size(); ++k) {
      const models::Linker& l = (*linkers)[k];
      const double d = (l.position - measured.position).norm();
      if (d >= r + BoundingRadius(l)) continue;
      overlapping.push_back(k);
      holds_them = holds_them && d + BoundingRadius(l) <= r;
    }
    if (overlapping.empty()) {
      measured.id = FreeLinkerId(*linkers);
      update.added.push_back(measured.id);
      linkers->push_back(measured);
    } else if (holds_them) {
      measured.id = (*linkers)[overlapping.front()].id;
      update.grown.push_back(measured.id);
      for (auto k = overlapping.rbegin(); k != overlapping.rend(); ++k)
        linkers->erase(linkers->begin() + static_cast<std::ptrdiff_t>(*k));
      linkers->insert(
          linkers->begin() + static_cast<std::ptrdiff_t>(overlapping.front()),
          measured);
    }
  }
  return update;
}

}  // namespace climb::tem
