// libFuzzer target: the point-cloud reader through its public API,
// tem::ReadCloud (a path): the input is written to a file in a scratch
// folder in /dev/shm and read back. One source, two targets: CLIMB_FUZZ_EXT
// is ".pcd" (pcd_fuzz) or ".ply" (ply_fuzz), the extension that picks the
// format. A CloudError is a correct rejection. A cloud that is read must
// hold finite points only, no more than the file announced (point_cloud.h);
// anything else aborts.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "fuzz_files.h"
#include "tem/point_cloud.h"

#ifndef CLIMB_FUZZ_EXT
#error "CLIMB_FUZZ_EXT must be \".pcd\" or \".ply\""
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  static const auto path = climb::fuzz::ScratchDir() / ("in" CLIMB_FUZZ_EXT);
  climb::fuzz::WriteBytes(path, climb::fuzz::AsText(data, size));
  climb::tem::CloudReadInfo info;
  climb::tem::PointCloud cloud;
  try {
    cloud = climb::tem::ReadCloud(path, &info);
  } catch (const climb::tem::CloudError&) {
    return 0;
  }
  if (cloud.size() + info.dropped_nonfinite != info.points_in_file)
    std::abort();
  for (const auto& p : cloud.points) {
    if (!p.allFinite()) std::abort();
  }
  return 0;
}
