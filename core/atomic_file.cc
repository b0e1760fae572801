#include "core/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>

namespace ostnav {
namespace fs = std::filesystem;
namespace {

[[noreturn]] void Fail(const fs::path& path, const std::string& what) {
  throw std::runtime_error(path.string() + ": " + what + ": " + std::strerror(errno));
}

// The next free `<path>.<N>`.
fs::path NextVersionPath(const fs::path& path) {
  int highest = 0;
  const std::string prefix = path.filename().string() + ".";
  std::error_code ec;
  const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string suffix = name.substr(prefix.size());
    if (suffix.empty() || suffix.find_first_not_of("0123456789") != std::string::npos) continue;
    highest = std::max(highest, std::stoi(suffix));
  }
  return fs::path(path.string() + "." + std::to_string(highest + 1));
}

}  // namespace

std::optional<fs::path> WriteFileAtomically(const fs::path& path, std::string_view contents,
                                            bool keep_previous) {
  const fs::path temporary = path.string() + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) Fail(temporary, "cannot create");
  std::size_t written = 0;
  while (written < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + written, contents.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int saved = errno;
      ::close(fd);
      ::unlink(temporary.c_str());
      errno = saved;
      Fail(temporary, "cannot write");
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const int saved = errno;
    ::unlink(temporary.c_str());
    errno = saved;
    Fail(temporary, "cannot flush");
  }

  std::optional<fs::path> kept;
  std::error_code ec;
  if (keep_previous && fs::exists(path, ec)) {
    // A hard link keeps the old version under its new name while `path` still names it, so there
    // is no moment without a file at `path`.
    kept = NextVersionPath(path);
    if (::link(path.c_str(), kept->c_str()) != 0) {
      const int saved = errno;
      ::unlink(temporary.c_str());
      errno = saved;
      Fail(*kept, "cannot keep the previous version");
    }
  }
  if (::rename(temporary.c_str(), path.c_str()) != 0) {
    const int saved = errno;
    ::unlink(temporary.c_str());
    errno = saved;
    Fail(path, "cannot replace");
  }
  // Make the rename itself durable.
  const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
  if (const int dir = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); dir >= 0) {
    ::fsync(dir);
    ::close(dir);
  }
  return kept;
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, "cannot open");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) Fail(path, "cannot read");
  return buffer.str();
}

}  // namespace ostnav
