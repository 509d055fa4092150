#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace climb::tem {

/// A cloud that cannot be read or written. The message names the file.
class CloudError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Points p_WQ in the world frame W, metres. Finite coordinates only (the
/// reader drops NaN/inf points and counts them).
struct PointCloud {
  std::vector<Eigen::Vector3f> points;

  size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
};

/// What ReadCloud found besides the points.
struct CloudReadInfo {
  size_t points_in_file{0};     // as the header says (width × height)
  size_t dropped_nonfinite{0};  // NaN or infinite points removed
};

/// Reads a .pcd (ASCII, binary or binary_compressed) or .ply file; the
/// extension decides. Non-finite points are dropped and counted in `info`.
/// Throws CloudError naming the file for a missing, unreadable, truncated
/// or malformed file, or an unknown extension.
PointCloud ReadCloud(const std::filesystem::path& path,
                     CloudReadInfo* info = nullptr);

/// Writes binary PCD (.pcd) or binary PLY (.ply), to a temporary name that
/// is renamed into place. Throws CloudError.
void WriteCloud(const PointCloud& cloud, const std::filesystem::path& path);

}  // namespace climb::tem
