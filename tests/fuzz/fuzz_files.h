#pragma once

// Helpers of the libFuzzer targets whose parsers read files, not text
// (tem::ReadCloud, sensors::ReadDataset): a private scratch folder in
// /dev/shm (memory, so that millions of inputs do not wear a disk) and a way
// to write an input's bytes there.

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace climb::fuzz {

/// The scratch folder of this process, /dev/shm/climb-fuzz-<pid> (the
/// system's temporary folder where there is no /dev/shm). Made on first use
/// and removed when the process exits normally (a crash leaves it for the
/// post-mortem).
inline const std::filesystem::path& ScratchDir() {
  struct Dir {
    std::filesystem::path path;
    Dir() {
      const std::filesystem::path shm = "/dev/shm";
      const std::filesystem::path base =
          std::filesystem::is_directory(shm)
              ? shm
              : std::filesystem::temp_directory_path();
      path = base / ("climb-fuzz-" + std::to_string(::getpid()));
      std::filesystem::create_directories(path);
    }
    ~Dir() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static const Dir dir;
  return dir.path;
}

/// Writes `bytes` to `path`, replacing what was there; aborts when it cannot
/// (the harness is broken then, not the parser).
inline void WriteBytes(const std::filesystem::path& path,
                       std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) std::abort();
}

/// The input as text.
inline std::string_view AsText(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

}  // namespace climb::fuzz
