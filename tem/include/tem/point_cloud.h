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
  size_t dropped_nonfinite{0};  // NaN or infinite points removed (a double
                                // beyond float's range is infinite here)
  /// Things the user should hear about, each naming the file; tem has no
  /// logger, the caller prints them. Today: more than half of the points
  /// were not finite ("scan.pcd: 1500000 of 2000000 points are not finite
  /// and were dropped").
  std::vector<std::string> warnings;
};

/// Reads a .pcd (ASCII, binary or binary_compressed) or .ply (ASCII,
/// binary little or big endian) file; the extension decides. The x, y, z
/// fields may be float or double (double is rounded to float); other fields
/// (colours, normals, intensity) are ignored. Non-finite points are dropped
/// and counted in `info`. Throws CloudError naming the file for a missing,
/// unreadable, truncated or malformed file, an unknown extension, a file
/// without x, y, z fields (the message lists the fields it has) or with a
/// coordinate field of another type (e.g. uchar) or with several values.
PointCloud ReadCloud(const std::filesystem::path& path,
                     CloudReadInfo* info = nullptr);

/// Writes binary PCD (.pcd) or binary PLY (.ply), to a temporary name that
/// is renamed into place. Throws CloudError.
void WriteCloud(const PointCloud& cloud, const std::filesystem::path& path);

}  // namespace climb::tem
