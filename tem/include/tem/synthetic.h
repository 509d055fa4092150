#pragma once

#include <cstdint>
#include <vector>

#include "models/truss.h"
#include "tem/point_cloud.h"

namespace climb::tem {

/// A synthetic truss cloud for tests and benchmarks: the surfaces of the
/// members and linkers (and optionally a ground patch), sampled uniformly
/// with Gaussian noise, with optional gaps (occlusions) cut out of members.
struct SyntheticOptions {
  double density{40000};  // surface points per m² (≈ a 5 mm grid)
  double noise{0.002};    // m, σ along each axis
  /// only the half of each cylinder facing this direction is sampled (as a
  /// scan from one side sees it); zero samples the whole surface
  Eigen::Vector3d view{0, -1, 0};
  bool ground{true};
  double ground_margin{0.5};  // m around the truss's footprint
  std::uint64_t seed{1};
  /// gaps: {member index, from s, to s} (m from a) left without points
  struct Gap {
    size_t member{0};
    double from{0};
    double to{0};
  };
  std::vector<Gap> gaps;
};

PointCloud SampleTrussCloud(const models::Truss& truss,
                            const SyntheticOptions& options);

}  // namespace climb::tem
