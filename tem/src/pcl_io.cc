// PCD and PLY reading and writing with PCL.
#include <fmt/format.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <string>
#include <system_error>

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

using PclCloud = pcl::PointCloud<pcl::PointXYZ>;

// reads a PCD file into `cloud`, after its header says it is one with x, y,
// z fields; throws CloudError
void ReadPcd(const std::filesystem::path& path, PclCloud* cloud) {
  pcl::PCDReader reader;
  pcl::PCLPointCloud2 header;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int version = 0, data_type = 0;
  unsigned int data_idx = 0;
  if (reader.readHeader(path.string(), header, origin, orientation, version,
                        data_type, data_idx) < 0) {
    throw CloudError(fmt::format(
        "{}: not a PCD file (its header could not be parsed)", path.string()));
  }
  bool has_xyz = false;
  for (const auto& f : header.fields) has_xyz |= f.name == "x";
  if (header.fields.empty()) {
    throw CloudError(fmt::format(
        "{}: not a PCD file (no FIELDS line in its header)", path.string()));
  }
  if (!has_xyz) {
    throw CloudError(
        fmt::format("{}: the PCD file has no x, y, z fields", path.string()));
  }
  // PCL indexes the first point of an empty cloud: skip the read
  int rc = 0;
  if (header.width * header.height > 0) rc = reader.read(path.string(), *cloud);
  if (rc < 0) {
    throw CloudError(fmt::format(
        "{}: the PCD data could not be read (truncated or corrupt: the "
        "header announces {} points)",
        path.string(), header.width * header.height));
  }
}

// reads a PLY file into `cloud`; throws CloudError
void ReadPly(const std::filesystem::path& path, PclCloud* cloud) {
  pcl::PLYReader reader;
  // as for PCD: PCL indexes the first vertex of an empty cloud
  std::ifstream in(path, std::ios::binary);
  std::string line;
  bool empty = false;
  while (std::getline(in, line) && line.rfind("end_header", 0) != 0) {
    empty |= line.rfind("element vertex 0", 0) == 0 &&
             line.find_first_not_of(" \r", 16) == std::string::npos;
  }
  int rc = 0;
  if (!empty) rc = reader.read(path.string(), *cloud);
  if (rc < 0) {
    throw CloudError(fmt::format(
        "{}: the PLY file could not be read (truncated, corrupt, or without "
        "x, y, z vertex properties)",
        path.string()));
  }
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
  PclCloud cloud;
  if (format == Format::kPcd) {
    ReadPcd(path, &cloud);
  } else {
    ReadPly(path, &cloud);
  }
  // the finite points; the others are counted
  PointCloud out;
  out.points.reserve(cloud.size());
  size_t dropped = 0;
  for (const pcl::PointXYZ& p : cloud.points) {
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) {
      out.points.push_back(p.getVector3fMap());
    } else {
      ++dropped;
    }
  }
  if (info) {
    info->points_in_file = cloud.size();
    info->dropped_nonfinite = dropped;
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
