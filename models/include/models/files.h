#pragma once

// Writing files so that a reader never sees half of one: the content goes to
// a temporary name in the same folder, which is then renamed over the file.

#include <cstddef>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace climb::models {

/// A file that could not be written: names the file and the system's reason.
class FileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Writes `size` bytes to `file` through "<file>.tmp-<pid>" and a rename,
/// so that `file` holds its old content or all of the new one. With
/// `durable`, the data and the folder entry are also flushed to the disk
/// (fsync) before and after the rename, so that the file survives a power
/// cut or a SIGKILL of the writer as one or the other; that costs a disk
/// round trip per file. Throws FileError naming the file and the reason (a
/// missing or read-only folder, a full disk); no temporary file is left.
void WriteFileAtomically(const std::filesystem::path& file, const void* data,
                         std::size_t size, bool durable = false);
inline void WriteFileAtomically(const std::filesystem::path& file,
                                const std::string& content,
                                bool durable = false) {
  WriteFileAtomically(file, content.data(), content.size(), durable);
}

}  // namespace climb::models
