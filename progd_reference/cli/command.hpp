#pragma once
// Subcommands of the `progd` executable. Each cmd_<name>.cpp defines a run function and registers it with a
// `const Registration reg{...}`, both in its own namespace progd::cli::cmd_<name> (and in an anonymous namespace
// inside it): the files may then be compiled as one translation unit (DYNGRAPH_UNITY_BUILD). main.cpp dispatches
// on the first argument; the registry is ordered by name, so the order the files register in does not matter.
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace progd::cli {

struct Command {
  std::string name;
  std::string summary;                                   // one line, shown by `progd --help`
  std::function<int(const std::vector<std::string>&)> run;  // arguments after the subcommand name
};

inline std::map<std::string, Command>& commands() {
  static std::map<std::string, Command> registry;
  return registry;
}

struct Registration {
  explicit Registration(Command c) { commands().emplace(c.name, std::move(c)); }
};

}  // namespace progd::cli
