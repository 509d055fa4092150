#pragma once

#include <filesystem>
#include <string>

namespace climb::scenarios {

/// An output directory written atomically: files go into a hidden staging
/// sibling ("<dir>.partial-<pid>") that Commit() renames to the final name,
/// replacing an earlier climbsim output there. If Commit() is never reached
/// (an error, an exception) the staging directory is removed, so no half
/// output is ever left under the final name.
class StagedOutputDir {
 public:
  /// Throws std::invalid_argument when `dir` exists and is not a directory,
  /// or is a non-empty directory that climbsim did not write (no marker
  /// file): climbsim never replaces a folder it did not create.
  explicit StagedOutputDir(std::filesystem::path dir);
  ~StagedOutputDir();
  StagedOutputDir(const StagedOutputDir&) = delete;
  StagedOutputDir& operator=(const StagedOutputDir&) = delete;

  /// Where to write now.
  const std::filesystem::path& staging() const { return staging_; }
  const std::filesystem::path& final_dir() const { return final_; }
  /// Writes `content` to staging()/name (via a temporary name + rename).
  void WriteFile(const std::string& name, const std::string& content) const;
  /// Moves the staging directory to the final name.
  void Commit();

  static constexpr const char* kMarker = ".climbsim-output";

 private:
  std::filesystem::path final_;
  std::filesystem::path staging_;
  bool committed_{false};
};

}  // namespace climb::scenarios
