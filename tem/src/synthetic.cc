// Synthetic truss clouds (sampled surfaces + noise) for tests and benchmarks.
#include "tem/synthetic.h"

#include <cmath>
#include <random>
#include <utility>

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

// Samples the truss's surfaces into one cloud. A class, because every
// surface draws from the one generator (the seed reproduces the cloud only
// if the draws keep their order) and shares the noise and the view test.
class Sampler {
 public:
  Sampler(const models::Truss& truss, const SyntheticOptions& o)
      : truss_(truss),
        o_(o),
        rng_(o.seed),
        uniform_(0.0, 1.0),
        noise_(0.0, o.noise),
        view_(o.view.norm() > 0 ? o.view.normalized()
                                : Eigen::Vector3d::Zero()) {}

  // the half of member i's cylinder surface facing the viewer (or all of
  // it), without its gaps
  void MemberSurface(size_t i) {
    const models::Member& m = truss_.members[i];
    const Eigen::Vector3d u = m.Direction();
    const Eigen::Vector3d e1 = models::ReferencePerpendicular(u);
    const Eigen::Vector3d e2 = u.cross(e1);
    const double area = 2 * M_PI * m.radius * m.Length();
    const size_t n = static_cast<size_t>(area * o_.density);
    for (size_t k = 0; k < n; ++k) {
      const double s = uniform_(rng_) * m.Length();
      const double phi = uniform_(rng_) * 2 * M_PI;
      const Eigen::Vector3d radial = std::cos(phi) * e1 + std::sin(phi) * e2;
      if (!Seen(radial)) continue;
      bool in_gap = false;
      for (const auto& g : o_.gaps) {
        in_gap |= g.member == i && s >= g.from && s <= g.to;
      }
      if (in_gap) continue;
      cloud_.points.push_back(Jitter(m.a + s * u + m.radius * radial));
    }
  }

  // the faces of a box linker facing the viewer, minus where members enter
  void BoxFaces(const models::Linker& l) {
    for (int axis = 0; axis < 3; ++axis) {
      for (double side : {-1.0, 1.0}) {
        Eigen::Vector3d normal = Eigen::Vector3d::Zero();
        normal[axis] = side;
        if (!Seen(normal)) continue;
        const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
        const double area = 4 * l.size[a1] * l.size[a2];
        const size_t n = static_cast<size_t>(area * o_.density);
        for (size_t k = 0; k < n; ++k) {
          Eigen::Vector3d p = l.position;
          p[axis] += side * l.size[axis];
          p[a1] += (2 * uniform_(rng_) - 1) * l.size[a1];
          p[a2] += (2 * uniform_(rng_) - 1) * l.size[a2];
          if (!InsideMember(truss_, p, 0.0)) cloud_.points.push_back(Jitter(p));
        }
      }
    }
  }

  // the half of a sphere linker facing the viewer, minus where members
  // enter
  void SphereSurface(const models::Linker& l) {
    const double r = l.size.x();
    const size_t n = static_cast<size_t>(4 * M_PI * r * r * o_.density);
    for (size_t k = 0; k < n; ++k) {
      const double z = 2 * uniform_(rng_) - 1, phi = 2 * M_PI * uniform_(rng_);
      const double rho = std::sqrt(1 - z * z);
      const Eigen::Vector3d normal(rho * std::cos(phi), rho * std::sin(phi), z);
      if (!Seen(normal)) continue;
      const Eigen::Vector3d p = l.position + r * normal;
      if (!InsideMember(truss_, p, 0.0)) cloud_.points.push_back(Jitter(p));
    }
  }

  // a ground patch under the members' footprint grown by ground_margin
  void GroundPatch() {
    Eigen::Vector3d lo = truss_.members[0].a, hi = lo;
    for (const models::Member& m : truss_.members) {
      lo = lo.cwiseMin(m.a).cwiseMin(m.b);
      hi = hi.cwiseMax(m.a).cwiseMax(m.b);
    }
    lo.array() -= o_.ground_margin;
    hi.array() += o_.ground_margin;
    const double area = (hi.x() - lo.x()) * (hi.y() - lo.y());
    const size_t n = static_cast<size_t>(area * o_.density);
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d p(lo.x() + uniform_(rng_) * (hi.x() - lo.x()),
                              lo.y() + uniform_(rng_) * (hi.y() - lo.y()),
                              truss_.ground_height);
      cloud_.points.push_back(Jitter(p));
    }
  }

  PointCloud Take() { return std::move(cloud_); }

 private:
  // p with Gaussian noise on each axis
  Eigen::Vector3f Jitter(const Eigen::Vector3d& p) {
    return Eigen::Vector3f(
        (p + Eigen::Vector3d(noise_(rng_), noise_(rng_), noise_(rng_)))
            .cast<float>());
  }

  // whether a surface with this normal faces the viewer (always without one)
  bool Seen(const Eigen::Vector3d& normal) const {
    return view_.isZero() || normal.dot(view_) > 0;
  }

  const models::Truss& truss_;
  const SyntheticOptions& o_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> uniform_;
  std::normal_distribution<double> noise_;
  const Eigen::Vector3d view_;
  PointCloud cloud_;
};

}  // namespace

PointCloud SampleTrussCloud(const models::Truss& truss,
                            const SyntheticOptions& o) {
  Sampler sampler(truss, o);
  // members: the half facing the viewer (or all) of each cylinder surface
  for (size_t i = 0; i < truss.members.size(); ++i) sampler.MemberSurface(i);
  // linkers: box faces or the sphere, minus where members enter them
  for (const models::Linker& l : truss.linkers) {
    if (l.shape == models::LinkerShape::kBox) {
      sampler.BoxFaces(l);
    } else {
      sampler.SphereSurface(l);
    }
  }
  // a ground patch under the truss
  if (o.ground && !truss.members.empty()) sampler.GroundPatch();
  return sampler.Take();
}

}  // namespace climb::tem
