#pragma once
/// \file
/// Crash-safe file output: data goes to a temporary file in the target's directory, is fsync'ed, and is
/// renamed over the target. Readers see either the old file or the complete new one, never a partial write;
/// the partial temporary file a kill leaves is removed by the next write of the same target.

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <string_view>

#include <fcntl.h>
#include <signal.h>
#include <sys/types.h>
#include <unistd.h>

#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph {

namespace detail {

/// Temporary files of write_file_atomically are named `.<target name>.tmp-<pid>-<random>` next to the target.
DYNGRAPH_DECL std::string atomic_temp_prefix(const std::filesystem::path& target)
#if DYNGRAPH_FUNCTION_BODIES
{
  return "." + target.filename().string() + ".tmp-";
}
#else
;
#endif

/// The pid in a temporary file name `<prefix><pid>-<digits>`, or -1 if `name` does not have that form.
inline long atomic_temp_owner(const std::string& name, const std::string& prefix) {
  if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) return -1;
  const std::string rest = name.substr(prefix.size());
  const auto dash = rest.find('-');
  if (dash == 0 || dash == std::string::npos || dash + 1 == rest.size()) return -1;
  if (rest.find_first_not_of("0123456789") != dash || rest.find_first_not_of("0123456789", dash + 1) != std::string::npos)
    return -1;
  if (dash > 9) return -1;  // not a pid
  return std::stol(rest.substr(0, dash));
}

/// Removes the temporary files a killed write_file_atomically left for `target`: regular files with exactly
/// our name pattern whose writing process no longer exists (a live writer's file is never touched, nor
/// anything else). Best effort: errors are ignored. Costs one listing of the target's directory.
DYNGRAPH_DECL void remove_orphan_temporaries(const std::filesystem::path& dir, const std::filesystem::path& target)
#if DYNGRAPH_FUNCTION_BODIES
{
  namespace fs = std::filesystem;
  const std::string prefix = atomic_temp_prefix(target);
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const long pid = atomic_temp_owner(it->path().filename().string(), prefix);
    if (pid <= 0 || pid == static_cast<long>(::getpid())) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive (or not ours to judge)
    std::error_code st_ec;
    if (!fs::is_regular_file(fs::symlink_status(it->path(), st_ec))) continue;
    fs::remove(it->path(), st_ec);
  }
}
#else
;
#endif

}  // namespace detail

/// Replaces `path` with `contents` atomically. Creates missing parent directories. Temporary files that an
/// earlier, killed writer of `path` left behind are removed first (detail::remove_orphan_temporaries).
/// Throws dyngraph::Error naming the path and the failing system call; the target is untouched on failure.
DYNGRAPH_DECL void write_file_atomically(const std::filesystem::path& path, std::string_view contents)
#if DYNGRAPH_FUNCTION_BODIES
{
  namespace fs = std::filesystem;
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error("cannot create directory " + dir.string() + ": " + ec.message());
  detail::remove_orphan_temporaries(dir, path);

  std::random_device rd;
  const fs::path tmp =
      dir / (detail::atomic_temp_prefix(path) + std::to_string(::getpid()) + "-" + std::to_string(rd()));
  auto fail = [&](const char* what) {
    const std::string reason = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw Error(std::string("writing ") + path.string() + ": " + what + " failed: " + reason);
  };

  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) fail("open of temporary file");
  const char* p = contents.data();
  std::size_t left = contents.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      ::close(fd);
      fail("write");
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    ::close(fd);
    fail("fsync");
  }
  if (::close(fd) != 0) fail("close");
  if (::rename(tmp.c_str(), path.c_str()) != 0) fail("rename");
  // Persist the directory entry too, so the rename survives a crash.
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}
#else
;
#endif

}  // namespace dyngraph
