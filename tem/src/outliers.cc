// Statistical outlier removal with exact k-nearest-neighbour searches in a
// uniform grid of cells.
#include "outliers.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <thread>
#include <utility>

namespace climb::tem::internal {
namespace {

// bits of a cell's key per axis: 2^21 cells of 5 mm span 10 km
constexpr int kBits = 21;
constexpr int64_t kMaxIndex = (int64_t{1} << kBits) - 1;

uint64_t Key(const Eigen::Array3i& c) {
  return static_cast<uint64_t>(c.x()) |
         (static_cast<uint64_t>(c.y()) << kBits) |
         (static_cast<uint64_t>(c.z()) << (2 * kBits));
}

// The finite points sorted into cubic cells, and a hash table from a
// cell's index to its stretch of the sorted points.
class Grid {
 public:
  Grid(const std::vector<Eigen::Vector3f>& points, double cell) {
    Eigen::Array3d lo = Eigen::Array3d::Constant(INFINITY), hi = -lo;
    for (const Eigen::Vector3f& p : points) {
      if (!p.allFinite()) continue;
      lo = lo.min(p.cast<double>().array());
      hi = hi.max(p.cast<double>().array());
    }
    // a cell large enough that every index fits its key's bits; cell
    // borders on multiples of it, as PCL's voxel grid has them
    cell_ = std::max(cell, (hi - lo).maxCoeff() / (kMaxIndex - 2));
    lo_ = (lo / cell_).floor() * cell_;
    std::vector<std::pair<uint64_t, uint32_t>> keyed;
    keyed.reserve(points.size());
    for (size_t i = 0; i < points.size(); ++i) {
      if (!points[i].allFinite()) continue;
      keyed.emplace_back(Key(CellOf(points[i])), static_cast<uint32_t>(i));
    }
    std::sort(keyed.begin(), keyed.end());
    order_.reserve(keyed.size());
    for (size_t i = 0; i < keyed.size(); ++i) {
      if (i == 0 || keyed[i].first != keyed[i - 1].first) {
        start_.push_back(static_cast<uint32_t>(i));
        cells_.push_back(CellOf(points[keyed[i].second]));
      }
      order_.push_back(keyed[i].second);
    }
    start_.push_back(static_cast<uint32_t>(keyed.size()));
    max_ = cells_.empty() ? Eigen::Array3i::Zero() : cells_[0];
    for (const Eigen::Array3i& c : cells_) max_ = max_.max(c);
    BuildTable();
  }

  size_t cells() const { return cells_.size(); }
  size_t points() const { return order_.size(); }
  const Eigen::Array3i& index(size_t c) const { return cells_[c]; }
  // the points of cell c: order()[start(c)] .. order()[start(c + 1) - 1]
  uint32_t start(size_t c) const { return start_[c]; }
  const std::vector<uint32_t>& order() const { return order_; }

  Eigen::Array3i CellOf(const Eigen::Vector3f& p) const {
    return ((p.cast<double>().array() - lo_) / cell_).floor().cast<int>();
  }

  /// The cell with index c, or -1 when it holds no point.
  int64_t Find(const Eigen::Array3i& c) const {
    if ((c < 0).any() || (c > max_).any()) return -1;
    const uint64_t key = Key(c);
    for (uint64_t slot = Hash(key);; slot = (slot + 1) & mask_) {
      const Slot& s = table_[slot];
      if (s.cell == 0) return -1;
      if (s.key == key) return s.cell - 1;
    }
  }

  /// The distance from p to the faces of the block of cells within r of
  /// cell c (every point outside the block lies farther away).
  double DistanceToBlockFaces(const Eigen::Vector3f& p, const Eigen::Array3i& c,
                              int r) const {
    const Eigen::Array3d q = p.cast<double>().array();
    const Eigen::Array3d below = q - (lo_ + (c - r).cast<double>() * cell_);
    const Eigen::Array3d above = lo_ + (c + r + 1).cast<double>() * cell_ - q;
    return std::min(below.minCoeff(), above.minCoeff());
  }

  /// True when the block within r of cell c holds every cell.
  bool BlockCoversGrid(const Eigen::Array3i& c, int r) const {
    return (c - r <= 0).all() && (c + r >= max_).all();
  }

 private:
  // the row's hash plus x: the cells along a row, which a search gathers
  // together, lie in neighbouring slots (often one cache line)
  uint64_t Hash(uint64_t key) const {
    const uint64_t x = key & kMaxIndex;
    return (((key - x) * 0x9E3779B97F4A7C15ull >> shift_) + x) & mask_;
  }

  void BuildTable() {
    int bits = 4;
    while ((size_t{1} << bits) < 2 * cells_.size()) ++bits;
    shift_ = 64 - bits;
    mask_ = (uint64_t{1} << bits) - 1;
    table_.assign(mask_ + 1, Slot{});
    for (size_t c = 0; c < cells_.size(); ++c) {
      const uint64_t key = Key(cells_[c]);
      uint64_t slot = Hash(key);
      while (table_[slot].cell != 0) slot = (slot + 1) & mask_;
      table_[slot] = {key, static_cast<uint32_t>(c + 1)};
    }
  }

  Eigen::Array3d lo_;  // the corner of cell (0, 0, 0)
  double cell_;
  std::vector<uint32_t> order_;  // point indices by cell
  std::vector<uint32_t> start_;  // each cell's first entry of order_, + end
  std::vector<Eigen::Array3i> cells_;  // each cell's index
  Eigen::Array3i max_;                 // the largest index on each axis
  struct Slot {
    uint64_t key{0};   // the cell's
    uint32_t cell{0};  // its number + 1; 0: an empty slot
  };
  std::vector<Slot> table_;  // the hash table, linear probing
  uint64_t mask_{0};
  int shift_{0};
};

// the squared distance as FLANN's L2_Simple (PCL's kd-tree) computes it:
// float differences, squares summed in order from 0
float Squared(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  float sum = 0.0f;
  for (int i = 0; i < 3; ++i) {
    const float d = a[i] - b[i];
    sum += d * d;
  }
  return sum;
}

// The cells at Chebyshev distance exactly r from one cell: 1 for r = 0.
double ShellCells(int r) {
  return r == 0 ? 1.0 : std::pow(2 * r + 1, 3) - std::pow(2 * r - 1, 3);
}

// The points around one cell, gathered shell by shell (the cells at
// Chebyshev distance 0, 1, 2, ...) as its points' searches need them, so
// that the points of a cell share the gathering.
class Block {
 public:
  Block(const Grid& grid, const std::vector<Eigen::Vector3f>& points)
      : grid_(grid), all_(points) {}

  void Reset(size_t cell) {
    cell_ = grid_.index(cell);
    for (std::vector<float>& axis : xyz_) axis.clear();
    shell_end_.clear();
  }

  const Eigen::Array3i& cell() const { return cell_; }
  size_t size() const { return xyz_[0].size(); }
  // the points' coordinates on axis a (0: x, 1: y, 2: z)
  const float* axis(int a) const { return xyz_[a].data(); }

  /// The end in points() of shell r, gathering the shells up to it.
  size_t ShellEnd(int r) {
    while (static_cast<int>(shell_end_.size()) <= r) AddShell();
    return shell_end_[r];
  }

 private:
  void AddShell() {
    const int r = static_cast<int>(shell_end_.size());
    for (int dz = -r; dz <= r; ++dz) {
      for (int dy = -r; dy <= r; ++dy) {
        const bool face = std::abs(dz) == r || std::abs(dy) == r;
        for (int dx = -r; dx <= r; dx += face ? 1 : 2 * r) {
          const int64_t c = grid_.Find(cell_ + Eigen::Array3i(dx, dy, dz));
          if (c < 0) continue;
          for (uint32_t j = grid_.start(c); j < grid_.start(c + 1); ++j)
            Add(all_[grid_.order()[j]]);
        }
      }
    }
    shell_end_.push_back(size());
  }

  const Grid& grid_;
  const std::vector<Eigen::Vector3f>& all_;
  Eigen::Array3i cell_;
  void Add(const Eigen::Vector3f& p) {
    for (int a = 0; a < 3; ++a) xyz_[a].push_back(p[a]);
  }

  // the points by axis, so that their distances are computed in SIMD lanes
  std::vector<float> xyz_[3];
  std::vector<size_t> shell_end_;
};

// The `need` smallest squared distances from q to the grid's points, the
// need-th in place, as the first `need` of `*selected`. Shells of `block`
// (around q's cell) are searched outwards until the need-th nearest lies
// within the faces of the shells searched, or, when the next shell has more
// cells than the grid holds (a point far from the rest), every point.
void NearestSquared(const Grid& grid, const std::vector<Eigen::Vector3f>& all,
                    const Eigen::Vector3f& q, size_t need, Block* block,
                    std::vector<float>* squared, std::vector<float>* selected) {
  squared->clear();
  for (int r = 1;; ++r) {
    if (r > 1 && ShellCells(r) > static_cast<double>(grid.cells())) {
      selected->clear();
      for (const uint32_t i : grid.order())
        selected->push_back(Squared(q, all[i]));
      break;
    }
    const size_t begin = squared->size(), end = block->ShellEnd(r);
    squared->resize(end);
    const float *x = block->axis(0), *y = block->axis(1), *z = block->axis(2);
    float* d = squared->data();
    for (size_t j = begin; j < end; ++j) {
      // as Squared(): lane by lane the same operations in the same order
      const float dx = q.x() - x[j], dy = q.y() - y[j], dz = q.z() - z[j];
      d[j] = dx * dx + dy * dy + dz * dz;
    }
    // the float squares err by a few ulps: a point beyond the faces is
    // farther than the need-th for certain only with this margin
    const double bound = grid.DistanceToBlockFaces(q, block->cell(), r);
    const float within = static_cast<float>(bound * bound * (1 - 1e-6));
    const bool all_in = grid.BlockCoversGrid(block->cell(), r);
    selected->resize(end);
    size_t m = 0;
    for (size_t j = 0; j < end; ++j) {
      (*selected)[m] = d[j];
      m += all_in || d[j] <= within ? 1 : 0;
    }
    selected->resize(m);
    if (selected->size() >= need || all_in) break;
  }
  std::nth_element(selected->begin(), selected->begin() + (need - 1),
                   selected->end());
}

}  // namespace

std::vector<float> MeanNeighbourDistances(
    const std::vector<Eigen::Vector3f>& points, int k, double cell, int threads,
    size_t* valid) {
  std::vector<float> distances(points.size(), 0.0f);
  const Grid grid(points, cell);
  *valid = grid.points();
  if (grid.points() == 0) return distances;
  const size_t need = std::min(static_cast<size_t>(k) + 1, grid.points());
  // blocks of cells handed out in turn, so that dense and sparse parts of
  // the cloud balance over the threads
  constexpr size_t kBlock = 512;
  std::atomic<size_t> next_block{0};
  const auto work = [&] {
    Block block(grid, points);
    std::vector<float> squared, nearest;
    for (size_t b = next_block++; b * kBlock < grid.cells(); b = next_block++) {
      for (size_t c = b * kBlock; c < std::min(grid.cells(), (b + 1) * kBlock);
           ++c) {
        block.Reset(c);
        for (uint32_t j = grid.start(c); j < grid.start(c + 1); ++j) {
          const uint32_t i = grid.order()[j];
          NearestSquared(grid, points, points[i], need, &block, &squared,
                         &nearest);
          std::sort(nearest.begin(), nearest.begin() + need);
          double sum = 0.0;  // [0] is the point itself (or one at it)
          for (size_t n = 1; n < need; ++n) sum += std::sqrt(nearest[n]);
          distances[i] = need > 1 ? static_cast<float>(sum / (need - 1)) : 0;
        }
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& thread : pool) thread.join();
  return distances;
}

std::vector<Eigen::Vector3f> RemoveStatisticalOutliers(
    const std::vector<Eigen::Vector3f>& points, int k, double stddev_mul,
    double spacing, const std::vector<float>* relative_spacing) {
  const int threads =
      static_cast<int>(std::clamp(std::thread::hardware_concurrency(), 1u, 8u));
  // most k-th neighbours of a surface sampled every `spacing` lie within
  // this, so that the 3x3x3 cells around a point hold them
  const double cell = spacing * std::sqrt((k + 1) / M_PI);
  size_t valid = 0;
  const std::vector<float> distances =
      MeanNeighbourDistances(points, k, cell, threads, &valid);
  // PCL's statistics, term for term (float squares summed in double), so
  // that the threshold and the points kept are PCL's
  double sum = 0, sq_sum = 0;
  for (const float& d : distances) {
    sum += d;
    sq_sum += d * d;
  }
  const double n = static_cast<double>(valid);
  const double variance = (sq_sum - sum * sum / n) / (n - 1);
  const double threshold = sum / n + stddev_mul * std::sqrt(variance);
  std::vector<Eigen::Vector3f> kept;
  kept.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const float d =
        relative_spacing ? distances[i] / (*relative_spacing)[i] : distances[i];
    if (!(d > threshold)) kept.push_back(points[i]);
  }
  return kept;
}

std::vector<float> RelativeSpacing(const std::vector<Eigen::Vector3f>& points,
                                   const models::CameraIntrinsics& K,
                                   const std::vector<Eigen::Isometry3d>& X_WO,
                                   double leaf, double min_range,
                                   double max_range) {
  // each frame's world-to-optical transform, in float like the points
  std::vector<Eigen::Matrix3f> R_OW;
  std::vector<Eigen::Vector3f> p_OW;
  for (const Eigen::Isometry3d& X : X_WO) {
    const Eigen::Isometry3d X_OW = X.inverse();
    R_OW.push_back(X_OW.linear().cast<float>());
    p_OW.push_back(X_OW.translation().cast<float>());
  }
  const float fx = static_cast<float>(K.fx), fy = static_cast<float>(K.fy);
  const float cx = static_cast<float>(K.cx), cy = static_cast<float>(K.cy);
  const float u_max = K.width - 0.5f, v_max = K.height - 0.5f;
  const double full = 1.0 / (leaf * leaf);  // samples per m² at `leaf`
  std::vector<float> relative(points.size(), 1.0f);
  for (size_t i = 0; i < points.size(); ++i) {
    double density = 0;  // samples per m² of the frames that saw it
    for (size_t j = 0; j < R_OW.size() && density < full; ++j) {
      const Eigen::Vector3f q = R_OW[j] * points[i] + p_OW[j];
      if (!(q.z() >= min_range && q.z() <= max_range)) continue;
      const float u = fx * q.x() / q.z() + cx, v = fy * q.y() / q.z() + cy;
      if (u < -0.5f || u > u_max || v < -0.5f || v > v_max) continue;
      density += double{fx} * fy / (double{q.z()} * q.z());
    }
    if (density > 0 && density < full)
      relative[i] = static_cast<float>(std::sqrt(full / density));
  }
  return relative;
}

}  // namespace climb::tem::internal
