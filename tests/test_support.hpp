#pragma once
// Helpers shared by the test suites: where the real data files are, and scratch directories.
#include <filesystem>
#include <string>

namespace dyngraph::testing {

// The build's absolute paths are compiled into one small object (test_support.cpp, progd_executable.cpp), never
// into the test files themselves, so every other test object is the same in any checkout and a clone in another
// folder gets ccache hits.

/// Root of the real data files (`../shared/data` beside the repository).
std::filesystem::path data_dir();
/// The repository's `tests/` folder (fixtures, fuzz regressions).
std::filesystem::path test_source_dir();
/// The progd program built beside the tests; defined only in the CLI test programs (dyngraph_progd_cli_test).
const char* progd_executable();

/// A fresh, empty directory under the system temp directory, removed when the object dies.
class ScratchDir {
public:
  // Defined in test_support.cpp, compiled once instead of in every test object.
  explicit ScratchDir(const std::string& tag);
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  ~ScratchDir();
  const std::filesystem::path& path() const { return path_; }

private:
  std::filesystem::path path_;
};

}  // namespace dyngraph::testing
