// progd: the command line of the ProgD reference model. `progd --help` lists the subcommands.
// CLI11 dispatches on the subcommand; each subcommand parses the rest of the line with its own Args (cli/args.hpp),
// so `progd COMMAND --help` is the command's own help.
#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>

#include "cli/args.hpp"
#include "cli/command.hpp"

namespace {

void print_overview(std::ostream& os) {
  os << "usage: progd COMMAND [OPTIONS]\n\ncommands:\n";
  std::vector<std::pair<std::string, std::string>> rows;
  for (const auto& [name, cmd] : progd::cli::commands()) rows.emplace_back(name, cmd.summary);
  progd::cli::Args::print_rows(os, rows);
  os << "\n`progd COMMAND --help` describes one command; `progd --version` prints the version.\n";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("the ProgD reference model", "progd");
  app.set_help_flag();  // the overview below replaces CLI11's help
  bool help = false, version = false;
  app.add_flag("-h,--help", help);
  app.add_flag("--version", version);
  for (const auto& [name, cmd] : progd::cli::commands()) {
    CLI::App* sub = app.add_subcommand(name, cmd.summary);
    sub->prefix_command();  // everything after the name, --help included, goes to the command's own parser
    sub->set_help_flag();
  }
  // `progd help` is the overview as well.
  const bool help_word = argc == 2 && std::string(argv[1]) == "help";
  try {
    if (!help_word) app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const std::string first = argc > 1 ? argv[1] : "";
    std::cerr << "progd: " << (first.rfind('-', 0) == 0 ? e.what() : "unknown command '" + first + "'") << "\n";
    print_overview(std::cerr);
    return 2;
  }
  if (version) {
    std::cout << "progd " << PROGD_VERSION << "\n";
    return 0;
  }
  if (help || help_word) {
    print_overview(std::cout);
    return 0;
  }
  for (CLI::App* sub : app.get_subcommands()) {
    const std::string name = sub->get_name();
    try {
      return progd::cli::commands().at(name).run(sub->remaining());
    } catch (const progd::cli::UsageError& e) {
      std::cerr << "progd " << name << ": " << e.what() << " (see progd " << name << " --help)\n";
      return 2;
    } catch (const std::exception& e) {
      std::cerr << "progd " << name << ": error: " << e.what() << "\n";
      return 1;
    }
  }
  print_overview(std::cerr);  // no command given
  return 2;
}
