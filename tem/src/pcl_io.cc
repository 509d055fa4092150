// PCD and PLY reading and writing with PCL.
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <system_error>
#include <vector>

#include "cloud_header.h"
#include "pcl_conversions.h"
#include "tem/point_cloud.h"

namespace climb::tem {
namespace {

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(c));
  return s;
}

enum class Format { kPcd, kPly };

Format FormatOf(const std::filesystem::path& path) {
  const std::string ext = Lower(path.extension().string());
  if (ext == ".pcd") return Format::kPcd;
  if (ext == ".ply") return Format::kPly;
  throw CloudError(fmt::format(
      "{}: unknown point-cloud extension '{}'; expected .pcd or .ply",
      path.string(), path.extension().string()));
}

// the type of a field as the file's format spells it (PCD: TYPE and SIZE;
// PLY: the property type), for messages
std::string TypeName(const pcl::PCLPointField& field, Format format) {
  struct Name {
    std::uint8_t datatype;
    const char* pcd;
    const char* ply;
  };
  using F = pcl::PCLPointField;
  static constexpr Name kNames[] = {
      {F::INT8, "TYPE I SIZE 1", "char"},
      {F::UINT8, "TYPE U SIZE 1", "uchar"},
      {F::INT16, "TYPE I SIZE 2", "short"},
      {F::UINT16, "TYPE U SIZE 2", "ushort"},
      {F::INT32, "TYPE I SIZE 4", "int"},
      {F::UINT32, "TYPE U SIZE 4", "uint"},
      {F::INT64, "TYPE I SIZE 8", "int64"},
      {F::UINT64, "TYPE U SIZE 8", "uint64"},
      {F::FLOAT32, "TYPE F SIZE 4", "float"},
      {F::FLOAT64, "TYPE F SIZE 8", "double"},
  };
  for (const Name& n : kNames) {
    if (n.datatype == field.datatype) {
      return format == Format::kPcd ? n.pcd : n.ply;
    }
  }
  return fmt::format("PCL datatype {}", field.datatype);
}

// where one coordinate lies in a point's bytes, and its precision
struct Coordinate {
  std::size_t offset{0};
  bool is_double{false};
};
using Xyz = std::array<Coordinate, 3>;

const pcl::PCLPointField* FindField(const pcl::PCLPointCloud2& cloud,
                                    const std::string& name) {
  for (const pcl::PCLPointField& f : cloud.fields) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

// throws CloudError naming the coordinates that `cloud` lacks and listing
// the fields it has (as PCL names them: PLY's nx becomes normal_x,
// red/green/blue become rgb)
void RequireXyz(const pcl::PCLPointCloud2& cloud,
                const std::filesystem::path& path) {
  std::vector<std::string> missing;
  for (const char* name : {"x", "y", "z"}) {
    if (!FindField(cloud, name)) missing.emplace_back(name);
  }
  if (missing.empty()) return;
  std::vector<std::string> names;
  for (const auto& f : cloud.fields) names.push_back(f.name);
  const std::string has =
      names.empty() ? std::string("it has no fields")
                    : fmt::format("it has: {}", fmt::join(names, " "));
  throw CloudError(fmt::format("{}: no {} field{}; {}", path.string(),
                               fmt::join(missing, ", "),
                               missing.size() > 1 ? "s" : "", has));
}

// the x, y and z fields of the file's points; throws CloudError when one
// is missing (RequireXyz), or cannot hold a coordinate (naming its type)
Xyz CoordinateFields(const pcl::PCLPointCloud2& cloud, Format format,
                     const std::filesystem::path& path) {
  RequireXyz(cloud, path);
  Xyz xyz;
  for (int axis = 0; axis < 3; ++axis) {
    const std::string name(1, "xyz"[axis]);
    const pcl::PCLPointField* field = FindField(cloud, name);
    const bool is_float = field->datatype == pcl::PCLPointField::FLOAT32;
    const bool is_double = field->datatype == pcl::PCLPointField::FLOAT64;
    if (!is_float && !is_double) {
      throw CloudError(fmt::format(
          "{}: field {} is {}; a coordinate must be {}", path.string(), name,
          TypeName(*field, format),
          format == Format::kPcd ? "TYPE F SIZE 4 or 8" : "float or double"));
    }
    if (field->count != 1) {
      throw CloudError(fmt::format(
          "{}: field {} has {} values per point; a coordinate has 1",
          path.string(), name, field->count));
    }
    const std::size_t size = is_double ? sizeof(double) : sizeof(float);
    if (field->offset + size > cloud.point_step) {
      throw CloudError(fmt::format(
          "{}: field {} lies outside the point ({} bytes at offset {} of "
          "{})",
          path.string(), name, size, field->offset, cloud.point_step));
    }
    xyz[axis] = {field->offset, is_double};
  }
  return xyz;
}

// PCL's readers throw more than their return codes say (std::out_of_range,
// boost's lexical casts, std::bad_alloc): every one is a file that could
// not be read
template <typename Read>
void ReadWithPcl(const std::filesystem::path& path, const char* format,
                 Read read) {
  int rc = -1;
  std::string why;
  try {
    rc = read();
  } catch (const std::exception& e) {
    why = fmt::format(": {}", e.what());
  }
  if (rc < 0) {
    throw CloudError(fmt::format(
        "{}: the {} data could not be read (truncated or corrupt{})",
        path.string(), format, why));
  }
}

// reads a PCD file whose header CheckPcdHeader passed, after PCL's own
// header says that it has usable x, y, z fields; throws CloudError
pcl::PCLPointCloud2 ReadPcd(const std::filesystem::path& path,
                            std::size_t points) {
  pcl::PCDReader reader;
  pcl::PCLPointCloud2 cloud;
  ReadWithPcl(path, "PCD",
              [&] { return reader.readHeader(path.string(), cloud); });
  CoordinateFields(cloud, Format::kPcd, path);
  // PCL indexes the first point of an empty cloud: the header is the cloud
  if (points > 0) {
    ReadWithPcl(path, "PCD", [&] { return reader.read(path.string(), cloud); });
  }
  return cloud;
}

// reads a PLY file's vertices, whose header CheckPlyHeader passed; throws
// CloudError
pcl::PCLPointCloud2 ReadPly(const std::filesystem::path& path) {
  pcl::PLYReader reader;
  pcl::PCLPointCloud2 cloud;
  ReadWithPcl(path, "PLY", [&] { return reader.read(path.string(), cloud); });
  return cloud;
}

// reads one coordinate of a point from its bytes, rounded to float
float CoordinateAt(const std::uint8_t* point, const Coordinate& c) {
  if (c.is_double) {
    double v;
    std::memcpy(&v, point + c.offset, sizeof v);
    return static_cast<float>(v);
  }
  float v;
  std::memcpy(&v, point + c.offset, sizeof v);
  return v;
}

// the finite points of `cloud` (row by row); the others are counted in
// `dropped`. Throws CloudError when the data is shorter than its header says.
PointCloud FinitePoints(const pcl::PCLPointCloud2& cloud, const Xyz& xyz,
                        const std::filesystem::path& path, size_t* dropped) {
  const std::size_t rows = cloud.height, cols = cloud.width;
  *dropped = 0;
  // a PLY camera viewport may make either 0 and the other 2^31
  if (rows * cols == 0) return PointCloud{};
  if (cloud.row_step < cols * cloud.point_step ||
      cloud.data.size() < rows * cloud.row_step) {
    throw CloudError(fmt::format(
        "{}: the data holds {} bytes; its header announces {} points of {} "
        "bytes (truncated or corrupt)",
        path.string(), cloud.data.size(), rows * cols, cloud.point_step));
  }
  PointCloud out;
  out.points.reserve(rows * cols);
  for (std::size_t row = 0; row < rows; ++row) {
    const std::uint8_t* p = cloud.data.data() + row * cloud.row_step;
    for (std::size_t col = 0; col < cols; ++col, p += cloud.point_step) {
      const Eigen::Vector3f q(CoordinateAt(p, xyz[0]), CoordinateAt(p, xyz[1]),
                              CoordinateAt(p, xyz[2]));
      if (q.allFinite()) {
        out.points.push_back(q);
      } else {
        ++*dropped;
      }
    }
  }
  return out;
}

}  // namespace

PointCloud ReadCloud(const std::filesystem::path& path, CloudReadInfo* info) {
  const Format format = FormatOf(path);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw CloudError(fmt::format("{}: no such file", path.string()));
  }
  if (std::filesystem::file_size(path, ec) == 0) {
    throw CloudError(fmt::format("{}: the file is empty", path.string()));
  }
  // PCL prints its own errors to stderr; ours say the same with the file
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  const internal::CloudHeader header = format == Format::kPcd
                                           ? internal::CheckPcdHeader(path)
                                           : internal::CheckPlyHeader(path);
  const pcl::PCLPointCloud2 cloud =
      format == Format::kPcd ? ReadPcd(path, header.points) : ReadPly(path);
  const size_t in_file = std::size_t{cloud.width} * cloud.height;
  // a PLY camera element's viewport sets PCL's width and height
  if (in_file != header.points) {
    throw CloudError(fmt::format(
        "{}: {} × {} points as read (a camera viewport or obj_info), but the "
        "header announces {}",
        path.string(), cloud.width, cloud.height, header.points));
  }
  // PCL's typed conversion (fromPCLPointCloud2 into PointXYZ) matches
  // fields by datatype too and leaves double x, y, z at 0: convert here
  const Xyz xyz = CoordinateFields(cloud, format, path);
  size_t dropped = 0;
  PointCloud out = FinitePoints(cloud, xyz, path, &dropped);
  if (info) {
    info->points_in_file = in_file;
    info->dropped_nonfinite = dropped;
    info->warnings.clear();
    if (2 * dropped > in_file) {
      info->warnings.push_back(
          fmt::format("{}: {} of {} points are not finite and were dropped",
                      path.string(), dropped, in_file));
    }
  }
  return out;
}

void WriteCloud(const PointCloud& cloud, const std::filesystem::path& path) {
  const Format format = FormatOf(path);
  const std::filesystem::path tmp =
      path.parent_path() /
      fmt::format(".{}.tmp-{}", path.filename().string(), ::getpid());
  const auto pcl_cloud = internal::ToPcl(cloud.points);
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  int rc = 0;
  if (cloud.empty()) {
    // PCL refuses to write an empty cloud; an empty binary PCD is valid
    std::ofstream out(tmp, std::ios::binary);
    out << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
           "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 0\n"
           "HEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 0\nDATA binary\n";
    rc = out.good() ? 0 : -1;
    if (format == Format::kPly) {
      out.close();
      std::ofstream ply(tmp, std::ios::binary | std::ios::trunc);
      ply << "ply\nformat binary_little_endian 1.0\nelement vertex 0\n"
             "property float x\nproperty float y\nproperty float z\n"
             "end_header\n";
      rc = ply.good() ? 0 : -1;
    }
  } else if (format == Format::kPcd) {
    rc = pcl::io::savePCDFileBinary(tmp.string(), *pcl_cloud);
  } else {
    rc = pcl::io::savePLYFileBinary(tmp.string(), *pcl_cloud);
  }
  std::error_code ec;
  if (rc < 0) {
    std::filesystem::remove(tmp, ec);
    throw CloudError(fmt::format("{}: could not be written", path.string()));
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw CloudError(fmt::format("{}: could not be written ({})", path.string(),
                                 ec.message()));
  }
}

}  // namespace climb::tem
