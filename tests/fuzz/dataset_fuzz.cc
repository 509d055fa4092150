// libFuzzer target: the TUM RGB-D dataset reader (sensors::ReadDataset and
// Dataset::LoadDepth). One input is three files cut at lines that read
// "%%": intrinsics.json, groundtruth.txt and the depth PNG of the one frame
// that a fixed depth.txt lists (missing parts are empty files). The
// harness's depth.txt is not fuzzed: its file names would let the fuzzer
// make the reader open any file of the machine. A DatasetError is a correct
// rejection; a dataset that loads must give a depth image of the
// intrinsics' size with finite depths >= 0, else the target aborts.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string_view>

#include "fuzz_files.h"
#include "sensors/dataset.h"

namespace {

namespace fs = std::filesystem;

// the part of `input` up to the next separator line, which `input` then
// skips; the rest of the input when there is none
std::string_view NextPart(std::string_view* input) {
  static constexpr std::string_view kSeparator = "\n%%\n";
  const size_t at = input->find(kSeparator);
  const std::string_view part = input->substr(0, at);
  input->remove_prefix(at == std::string_view::npos ? input->size()
                                                    : at + kSeparator.size());
  return part;
}

// the folder of the dataset, its depth.txt written once
const fs::path& DatasetDir() {
  static const fs::path dir = [] {
    const fs::path d = climb::fuzz::ScratchDir() / "dataset";
    fs::create_directories(d / "depth");
    climb::fuzz::WriteBytes(d / "depth.txt",
                            "# timestamp filename\n0.000000 depth/0.png\n");
    return d;
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  const fs::path& dir = DatasetDir();
  std::string_view input = climb::fuzz::AsText(data, size);
  climb::fuzz::WriteBytes(dir / "intrinsics.json", NextPart(&input));
  climb::fuzz::WriteBytes(dir / "groundtruth.txt", NextPart(&input));
  climb::fuzz::WriteBytes(dir / "depth" / "0.png", input);
  try {
    const climb::sensors::Dataset dataset = climb::sensors::ReadDataset(dir);
    const climb::models::DepthImage depth = dataset.LoadDepth(0);
    if (depth.width != dataset.K.width || depth.height != dataset.K.height)
      std::abort();
    for (const float z : depth.depth) {
      if (!std::isfinite(z) || z < 0) std::abort();
    }
  } catch (const climb::sensors::DatasetError&) {
  }
  return 0;
}
