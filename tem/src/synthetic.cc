// Synthetic truss clouds (sampled surfaces + noise) for tests and benchmarks.
#include "tem/synthetic.h"

#include <cmath>
#include <random>

namespace climb::tem {
namespace {

// true when p lies inside (or on) a member's cylinder grown by `margin`
bool InsideMember(const models::Truss& truss, const Eigen::Vector3d& p,
                  double margin) {
  for (const models::Member& m : truss.members) {
    const Eigen::Vector3d u = m.Direction();
    const Eigen::Vector3d d = p - m.a;
    const double s = d.dot(u);
    if (s < -0.2 || s > m.Length() + 0.2) continue;
    if ((d - s * u).norm() < m.radius + margin) return true;
  }
  return false;
}

}  // namespace

PointCloud SampleTrussCloud(const models::Truss& truss,
                            const SyntheticOptions& o) {
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, o.noise);
  PointCloud cloud;
  const Eigen::Vector3d view =
      o.view.norm() > 0 ? o.view.normalized() : Eigen::Vector3d::Zero();
  const auto jitter = [&](const Eigen::Vector3d& p) {
    return Eigen::Vector3f(
        (p + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)))
            .cast<float>());
  };
  const auto seen = [&](const Eigen::Vector3d& normal) {
    return view.isZero() || normal.dot(view) > 0;
  };

  // members: the half facing the viewer (or all) of each cylinder surface
  for (size_t i = 0; i < truss.members.size(); ++i) {
    const models::Member& m = truss.members[i];
    const Eigen::Vector3d u = m.Direction();
    const Eigen::Vector3d e1 = models::ReferencePerpendicular(u);
    const Eigen::Vector3d e2 = u.cross(e1);
    const double area = 2 * M_PI * m.radius * m.Length();
    const size_t n = static_cast<size_t>(area * o.density);
    for (size_t k = 0; k < n; ++k) {
      const double s = uniform(rng) * m.Length();
      const double phi = uniform(rng) * 2 * M_PI;
      const Eigen::Vector3d radial = std::cos(phi) * e1 + std::sin(phi) * e2;
      if (!seen(radial)) continue;
      bool in_gap = false;
      for (const auto& g : o.gaps) {
        in_gap |= g.member == i && s >= g.from && s <= g.to;
      }
      if (in_gap) continue;
      cloud.points.push_back(jitter(m.a + s * u + m.radius * radial));
    }
  }

  // linkers: box faces or the sphere, minus where members enter them
  for (const models::Linker& l : truss.linkers) {
    if (l.shape == models::LinkerShape::kBox) {
      for (int axis = 0; axis < 3; ++axis) {
        for (double side : {-1.0, 1.0}) {
          Eigen::Vector3d normal = Eigen::Vector3d::Zero();
          normal[axis] = side;
          if (!seen(normal)) continue;
          const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
          const double area = 4 * l.size[a1] * l.size[a2];
          const size_t n = static_cast<size_t>(area * o.density);
          for (size_t k = 0; k < n; ++k) {
            Eigen::Vector3d p = l.position;
            p[axis] += side * l.size[axis];
            p[a1] += (2 * uniform(rng) - 1) * l.size[a1];
            p[a2] += (2 * uniform(rng) - 1) * l.size[a2];
            if (!InsideMember(truss, p, 0.0)) cloud.points.push_back(jitter(p));
          }
        }
      }
    } else {
      const double r = l.size.x();
      const size_t n = static_cast<size_t>(4 * M_PI * r * r * o.density);
      for (size_t k = 0; k < n; ++k) {
        const double z = 2 * uniform(rng) - 1, phi = 2 * M_PI * uniform(rng);
        const double rho = std::sqrt(1 - z * z);
        const Eigen::Vector3d normal(rho * std::cos(phi), rho * std::sin(phi),
                                     z);
        if (!seen(normal)) continue;
        const Eigen::Vector3d p = l.position + r * normal;
        if (!InsideMember(truss, p, 0.0)) cloud.points.push_back(jitter(p));
      }
    }
  }

  // a ground patch under the truss
  if (o.ground && !truss.members.empty()) {
    Eigen::Vector3d lo = truss.members[0].a, hi = lo;
    for (const models::Member& m : truss.members) {
      lo = lo.cwiseMin(m.a).cwiseMin(m.b);
      hi = hi.cwiseMax(m.a).cwiseMax(m.b);
    }
    lo.array() -= o.ground_margin;
    hi.array() += o.ground_margin;
    const double area = (hi.x() - lo.x()) * (hi.y() - lo.y());
    const size_t n = static_cast<size_t>(area * o.density);
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d p(lo.x() + uniform(rng) * (hi.x() - lo.x()),
                              lo.y() + uniform(rng) * (hi.y() - lo.y()),
                              truss.ground_height);
      cloud.points.push_back(jitter(p));
    }
  }
  return cloud;
}

}  // namespace climb::tem
