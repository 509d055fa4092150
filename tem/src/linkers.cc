// InferLinkers: nodes where modelled members meet (no PCL here).

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <vector>

#include "tem/modelling.h"

namespace climb::tem {

namespace {

// Union–find over member ends (2 per member: a = 2i, b = 2i + 1).
int Root(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

std::vector<models::Linker> InferLinkers(
    const std::vector<models::Member>& members, double join_distance,
    double min_radius, double max_parallel_angle, double inflation) {
  const int n = 2 * static_cast<int>(members.size());
  auto end = [&](int e) -> const Eigen::Vector3d& {
    const models::Member& m = members[static_cast<size_t>(e / 2)];
    return e % 2 == 0 ? m.a : m.b;
  };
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
      if ((end(i) - end(j)).norm() < join_distance)
        parent[Root(parent, i)] = Root(parent, j);
    }
  }
  // nodes in order of their first end; a node needs two members
  std::vector<models::Linker> linkers;
  std::vector<bool> done(static_cast<size_t>(n), false);
  for (int i = 0; i < n; ++i) {
    const int root = Root(parent, i);
    if (done[static_cast<size_t>(root)]) continue;
    done[static_cast<size_t>(root)] = true;
    std::vector<int> ends;
    for (int j = 0; j < n; ++j)
      if (Root(parent, j) == root) ends.push_back(j);
    if (ends.size() < 2) continue;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (int e : ends) centre += end(e);
    centre /= static_cast<double>(ends.size());
    // members end on the linker's faces; its corners reach further: a
    // cube whose faces the ends touch has its corners √3 times as far, a
    // sphere no further. 1.5 covers most of a box and keeps the node small
    double reach = 0;
    for (int e : ends) reach = std::max(reach, (end(e) - centre).norm());
    const double radius = std::max(min_radius, inflation * reach);
    models::Linker l;
    l.id = "n" + std::to_string(linkers.size());
    l.position = centre;
    l.shape = models::LinkerShape::kSphere;
    l.size = Eigen::Vector3d(radius, radius, radius);
    linkers.push_back(l);
  }
  return linkers;
}

}  // namespace climb::tem
