#pragma once
// Helpers shared by the test suites: where the real data files are, and scratch directories.
#include <filesystem>
#include <random>
#include <string>

namespace dyngraph::testing {

/// Root of the real data files (`../shared/data` beside the repository).
inline std::filesystem::path data_dir() { return std::filesystem::path(DYNGRAPH_DATA_DIR); }

/// A fresh, empty directory under the system temp directory, removed when the object dies.
class ScratchDir {
public:
  explicit ScratchDir(const std::string& tag) {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() / ("dyngraph-" + tag + "-" + std::to_string(rd()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }

private:
  std::filesystem::path path_;
};

}  // namespace dyngraph::testing
