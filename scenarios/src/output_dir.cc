#include "scenarios/output_dir.h"

#include <fmt/format.h>
#include <unistd.h>

#include <stdexcept>

#include "models/files.h"

namespace climb::scenarios {

namespace fs = std::filesystem;

StagedOutputDir::StagedOutputDir(fs::path dir) : final_(std::move(dir)) {
  if (final_.empty())
    throw std::invalid_argument("--out: an output directory is required");
  if (final_.filename().empty())
    final_ = final_.parent_path();  // "out/" → "out"
  // refuse to replace anything climbsim did not write
  if (fs::exists(final_)) {
    if (!fs::is_directory(final_)) {
      throw std::invalid_argument(fmt::format(
          "--out {}: exists and is not a directory; choose another path",
          final_.string()));
    }
    if (!fs::is_empty(final_) && !fs::exists(final_ / kMarker)) {
      throw std::invalid_argument(fmt::format(
          "--out {}: is a non-empty directory that climbsim did not write; "
          "refusing to replace it (choose a new or empty directory)",
          final_.string()));
    }
  }
  const fs::path parent =
      final_.has_parent_path() ? final_.parent_path() : fs::path(".");
  staging_ = parent / fmt::format(".{}.partial-{}", final_.filename().string(),
                                  ::getpid());
  try {
    fs::create_directories(parent);
    fs::remove_all(staging_);
    fs::create_directories(staging_);
    WriteFile(kMarker, "written by climbsim\n");
  } catch (const fs::filesystem_error& e) {
    std::error_code ec;
    fs::remove_all(staging_, ec);  // a throwing constructor runs no destructor
    throw models::FileError(fmt::format(
        "--out {}: cannot create it: {}; check that the folder is writable "
        "and has space (or choose another output)",
        final_.string(), e.code().message()));
  } catch (...) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
    throw;
  }
}

StagedOutputDir::~StagedOutputDir() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

void StagedOutputDir::WriteFile(const std::string& name,
                                const std::string& content) const {
  const fs::path target = staging_ / name;
  fs::create_directories(target.parent_path());
  models::WriteFileAtomically(target, content);
}

void StagedOutputDir::Commit() {
  // move an earlier output aside, put the new one in place, drop the old
  const fs::path old = final_.string() + fmt::format(".old-{}", ::getpid());
  const bool had_old = fs::exists(final_);
  if (had_old) fs::rename(final_, old);
  fs::rename(staging_, final_);
  committed_ = true;
  if (had_old) fs::remove_all(old);
}

}  // namespace climb::scenarios
