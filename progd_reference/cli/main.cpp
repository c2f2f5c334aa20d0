// progd: the command line of the ProgD reference model. `progd --help` lists the subcommands.
#include <exception>
#include <iostream>

#include "cli/args.hpp"
#include "cli/command.hpp"

namespace {
void print_overview() {
  std::cout << "usage: progd COMMAND [OPTIONS]\n\ncommands:\n";
  for (const auto& [name, cmd] : progd::cli::commands()) {
    std::string left = "  " + name;
    if (left.size() < 14) left.resize(14, ' ');
    std::cout << left << " " << cmd.summary << "\n";
  }
  std::cout << "\n`progd COMMAND --help` describes one command.\n";
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h" ||
      std::string(argv[1]) == "help") {
    print_overview();
    return argc < 2 ? 2 : 0;
  }
  const std::string name = argv[1];
  auto it = progd::cli::commands().find(name);
  if (it == progd::cli::commands().end()) {
    std::cerr << "progd: unknown command '" << name << "'\n";
    print_overview();
    return 2;
  }
  const std::vector<std::string> rest(argv + 2, argv + argc);
  try {
    return it->second.run(rest);
  } catch (const progd::cli::UsageError& e) {
    std::cerr << "progd " << name << ": " << e.what() << " (see progd " << name << " --help)\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "progd " << name << ": error: " << e.what() << "\n";
    return 1;
  }
}
