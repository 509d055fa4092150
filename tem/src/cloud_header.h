#pragma once

// The header checks that tem::ReadCloud makes before PCL reads a file.
// PCL 1.13's PCD and PLY readers trust their headers: a missing keyword
// value throws std::out_of_range, a leading space before obj_info or an
// odd vertex property trips an assertion (abort), and the point counts a
// header claims are allocated before any data is read (GBs for a 60-byte
// file). These checks accept a strict subset of what PCL accepts, the
// headers that PCL, Open3D and the format descriptions write, and bound
// every count by the bytes the file holds, so that what passes is safe to
// hand to PCL. Each throws CloudError naming the file, the line and what is
// allowed. No PCL here: this file is cheap to compile and to unit-test.

#include <cstddef>
#include <filesystem>

namespace climb::tem::internal {

/// What a checked header announces.
struct CloudHeader {
  /// points (PCD: WIDTH × HEIGHT; PLY: rows of the vertex element)
  std::size_t points{0};
};

/// Checks a PCD header: the keywords in the order of PCD v0.7 (VERSION,
/// COUNT, HEIGHT and VIEWPOINT may be left out), each value of its kind,
/// POINTS = WIDTH × HEIGHT, and the data long enough for the points
/// (binary), their values (ascii), or the sizes of its lzf block
/// (binary_compressed). Throws CloudError.
CloudHeader CheckPcdHeader(const std::filesystem::path& path);

/// Checks a PLY header: ply, one format line before the elements, known
/// property types, no list property in the vertex or camera elements, no
/// range_grid (an organized PCL cloud), red/green/blue as consecutive uchar
/// properties when they are uchar, obj_info num_cols × num_rows equal to
/// the vertices, and the data long enough for every element's rows.
/// Throws CloudError.
CloudHeader CheckPlyHeader(const std::filesystem::path& path);

}  // namespace climb::tem::internal
