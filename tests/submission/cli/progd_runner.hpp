#pragma once
// Running the progd executable from the CLI tests: its exit status and combined output.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace progd_test {

struct Run {
  int status;  ///< exit status (WEXITSTATUS), -1 if the process did not exit normally
  std::string output;  ///< stdout and stderr
};

/// Runs `progd ARGS` (ARGS as a shell would split them) in directory `cwd`, output captured in `log`.
inline Run progd(const std::string& args, const std::filesystem::path& log, const std::filesystem::path& cwd = ".") {
  const std::string cmd = "cd \"" + cwd.string() + "\" && \"" + dyngraph::testing::progd_executable() + "\" " + args + " > \"" +
                          std::filesystem::absolute(log).string() + "\" 2>&1";
  const int raw = std::system(cmd.c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, ss.str()};
}

inline nlohmann::json read_json(const std::filesystem::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

inline std::string quoted(const std::filesystem::path& p) { return "\"" + p.string() + "\""; }

}  // namespace progd_test
