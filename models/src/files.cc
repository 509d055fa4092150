#include "models/files.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace climb::models {

namespace fs = std::filesystem;

namespace {

// Writes all of data to fd, retrying short writes; false on an error.
bool WriteAll(int fd, const char* data, std::size_t size) {
  std::size_t written = 0;
  while (written < size) {
    const ssize_t n = ::write(fd, data + written, size - written);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return false;
    written += static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

void WriteFileAtomically(const fs::path& file, const void* data,
                         std::size_t size, bool durable) {
  const fs::path temp =
      file.string() + fmt::format(".tmp-{}", static_cast<long>(::getpid()));
  const auto fail = [&](const char* what, int error) {
    ::unlink(temp.c_str());
    throw FileError(fmt::format(
        "cannot write {}: {} failed: {}; check that the folder exists, is "
        "writable and has space (or choose another output)",
        file.string(), what, std::strerror(error)));
  };
  const int fd =
      ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("creating a temporary file", errno);
  if (!WriteAll(fd, static_cast<const char*>(data), size)) {
    const int error = errno;
    ::close(fd);
    fail("writing", error);
  }
  if (durable && ::fsync(fd) != 0) {
    const int error = errno;
    ::close(fd);
    fail("fsync", error);
  }
  // close reports deferred write errors (e.g. NFS, a full quota)
  if (::close(fd) != 0) fail("closing", errno);
  if (std::rename(temp.c_str(), file.c_str()) != 0) fail("renaming", errno);
  if (durable) {
    const fs::path dir = file.has_parent_path() ? file.parent_path() : ".";
    const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_CLOEXEC);
    if (dir_fd >= 0) {
      ::fsync(dir_fd);
      ::close(dir_fd);
    }
  }
}

}  // namespace climb::models
