// The progd command line itself: help text of the program and of every subcommand, and bad arguments, each
// refused with exit status 2, a message naming the option, and nothing written.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "progd_runner.hpp"
#include "test_support.hpp"

namespace {

using progd_test::progd;
using progd_test::quoted;
using progd_test::Run;
namespace fs = std::filesystem;

const std::vector<std::string> kCommands = {"eval", "generate", "inspect", "metrics", "plot", "predict"};

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

/// Column where the description starts in a two-column row "  NAME   description": after the first run of two
/// or more spaces that follows the name. npos for a continuation line (only indentation before the text).
std::size_t description_column(const std::string& row) {
  const std::size_t name = row.find_first_not_of(' ');
  if (name != 2) return std::string::npos;
  const std::size_t gap = row.find("  ", name);
  return gap == std::string::npos ? std::string::npos : row.find_first_not_of(' ', gap);
}

/// The rows after `header` up to the next blank line.
std::vector<std::string> section(const std::string& text, const std::string& header) {
  std::vector<std::string> out;
  bool in = false;
  for (const std::string& line : lines_of(text)) {
    if (in && line.empty()) break;
    if (in) out.push_back(line);
    if (line == header) in = true;
  }
  return out;
}

bool empty_dir(const fs::path& p) { return fs::is_directory(p) && fs::is_empty(p); }

}  // namespace

TEST_CASE("progd --help lists every command with aligned summaries") {
  dyngraph::testing::ScratchDir dir("progd-help");
  for (const std::string form : {"--help", "-h", "help"}) {
    const Run r = progd(form, dir.path() / "log");
    REQUIRE_MESSAGE(r.status == 0, r.output);
    const std::vector<std::string> rows = section(r.output, "commands:");
    std::set<std::string> names;
    std::set<std::size_t> columns;
    for (const std::string& row : rows) {
      names.insert(row.substr(2, row.find(' ', 2) - 2));
      columns.insert(description_column(row));
    }
    for (const std::string& c : kCommands) CHECK_MESSAGE(names.count(c) == 1, c);
    CHECK(columns.size() == 1);  // one description column
  }
  Run r = progd("", dir.path() / "log");
  CHECK(r.status == 2);  // no command: the overview, as a usage error
  CHECK(r.output.find("commands:") != std::string::npos);
  r = progd("frobnicate", dir.path() / "log");
  CHECK(r.status == 2);
  CHECK(r.output.find("unknown command 'frobnicate'") != std::string::npos);
  r = progd("--version", dir.path() / "log");
  CHECK(r.status == 0);
  CHECK(r.output.rfind("progd ", 0) == 0);
}

TEST_CASE("every subcommand's --help shows its usage and one aligned row per option") {
  dyngraph::testing::ScratchDir dir("progd-sub-help");
  for (const std::string& c : kCommands) {
    CAPTURE(c);
    const Run r = progd(c + " --help", dir.path() / "log");
    REQUIRE_MESSAGE(r.status == 0, r.output);
    CHECK(r.output.rfind("usage: progd " + c, 0) == 0);
    const std::vector<std::string> rows = section(r.output, "options:");
    REQUIRE(rows.size() >= 3);
    std::set<std::size_t> columns;
    bool help_row = false, file_row = false;
    for (const std::string& row : rows) {
      const std::size_t col = description_column(row);
      if (col != std::string::npos) {
        columns.insert(col);
      } else {
        REQUIRE(!columns.empty());
        CHECK(row.find_first_not_of(' ') == *columns.begin());  // a wrapped description stays in its column
      }
      help_row = help_row || row.find("--help") != std::string::npos;
      file_row = file_row || row.find("--options-file FILE") != std::string::npos;
    }
    CHECK(columns.size() == 1);
    CHECK(help_row);
    CHECK(file_row);
  }
  // Typed options show their range and default.
  const Run r = progd("generate --help", dir.path() / "log");
  CHECK(r.output.find("--cases N") != std::string::npos);
  CHECK(r.output.find("in [1, 100000] (required)") != std::string::npos);
  CHECK(r.output.find("in [0, 1] (default: 0.2)") != std::string::npos);
}

TEST_CASE("progd generate refuses bad arguments before writing anything") {
  dyngraph::testing::ScratchDir dir("progd-gen-args");
  const fs::path out = dir.path() / "out";
  struct Bad {
    std::string args, message;
  };
  const std::vector<Bad> cases = {
      {"--cases 99999999999999999999 --seed 1", "--cases: expects an integer in [1, 100000], got '99999999999999999999'"},
      {"--cases 100001 --seed 1", "--cases: expects an integer in [1, 100000]"},
      {"--cases 0 --seed 1", "--cases: expects an integer"},
      {"--cases 1e3 --seed 1", "--cases: expects an integer"},
      {"--cases 10 --seed 18446744073709551616", "--seed: expects an unsigned integer in [0, 18446744073709551615]"},
      {"--cases 10 --seed -1", "--seed: expects an unsigned integer"},
      {"--cases 10 --seed 1 --kinds intersection,intersection", "kind 'intersection' is given twice in --kinds"},
      {"--cases 10 --seed 1 --kinds intersection --kinds roundabout,intersection", "given twice"},
      {"--cases 10 --seed 1 --kinds highway", "unknown kind 'highway'"},
      {"--cases 10 --seed 1 --kinds ,", "--kinds"},
      {"--cases 10 --seed 1 --split-val 1.5", "--split-val: expects a number in [0, 1], got '1.5'"},
      {"--cases 10 --seed 1 --split-val nan", "--split-val: expects a number"},
      {"--cases 10 --seed 1 --split-val 0.6 --split-test 0.6", "must sum to at most 1"},
      {"--cases 10", "--seed is required"},
      {"--cases 10 --seed 1 --bogus 3", "--bogus"},
  };
  for (const Bad& b : cases) {
    CAPTURE(b.args);
    const Run r = progd("generate --out " + quoted(out) + " " + b.args, dir.path() / "log");
    CHECK(r.status == 2);
    CHECK_MESSAGE(r.output.find(b.message) != std::string::npos, r.output);
    CHECK_MESSAGE(r.output.find("(see progd generate --help)") != std::string::npos, r.output);
    CHECK(!fs::exists(out));
  }
  // --out "" would be the current directory: refused, and the working directory stays empty.
  const fs::path cwd = dir.path() / "cwd";
  fs::create_directories(cwd);
  const Run r = progd("generate --out \"\" --cases 5 --seed 1", dir.path() / "log", cwd);
  CHECK(r.status == 2);
  CHECK(r.output.find("--out: needs a non-empty value") != std::string::npos);
  CHECK(empty_dir(cwd));
}

TEST_CASE("progd generate refuses a used directory unless --force, which replaces it") {
  dyngraph::testing::ScratchDir dir("progd-gen-force");
  const fs::path out = dir.path() / "data";
  const std::string gen = "generate --out " + progd_test::quoted(out) + " --seed 3 --kinds intersection,merge --split-val 0.5 --cases ";
  Run r = progd(gen + "10", dir.path() / "log");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  { std::ofstream(out / "train" / "stale_train.csv") << "stale\n"; }
  const auto before = fs::last_write_time(out / "synthetic_manifest.json");

  r = progd(gen + "4", dir.path() / "log");
  CHECK(r.status == 2);
  CHECK(r.output.find("is not empty; give --force") != std::string::npos);
  CHECK(fs::exists(out / "train" / "stale_train.csv"));
  CHECK(fs::last_write_time(out / "synthetic_manifest.json") == before);

  r = progd(gen + "4 --force", dir.path() / "log");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  CHECK(!fs::exists(out / "train" / "stale_train.csv"));
  // What the manifest says is what is on disk: 2 kinds x (train, val) CSVs of 1 case each + 2 maps + the manifest.
  const nlohmann::json manifest = progd_test::read_json(out / "synthetic_manifest.json");
  CHECK(manifest["cases"] == 4);
  std::size_t files = 0;
  for (const auto& e : fs::recursive_directory_iterator(out)) files += e.is_regular_file() ? 1 : 0;
  CHECK(files == 7);
  r = progd("inspect " + progd_test::quoted(out), dir.path() / "log");
  CHECK(r.output.find("total: 7 files, 2 maps") != std::string::npos);
  CHECK(r.output.find(", 4 cases,") != std::string::npos);

  // --force replaces only a generated data set.
  const fs::path other = dir.path() / "other";
  fs::create_directories(other);
  { std::ofstream(other / "notes.txt") << "keep me\n"; }
  r = progd("generate --out " + progd_test::quoted(other) + " --seed 1 --cases 4 --force", dir.path() / "log");
  CHECK(r.status == 2);
  CHECK(r.output.find("holds no synthetic_manifest.json") != std::string::npos);
  CHECK(fs::exists(other / "notes.txt"));
  CHECK(!fs::exists(other / "maps"));
}

TEST_CASE("options come from an options file; the command line wins") {
  dyngraph::testing::ScratchDir dir("progd-options-file");
  { std::ofstream(dir.path() / "gen.toml") << "cases = 3\nseed = 5\nkinds = [\"roundabout\"]\nsplit-val = 0.0\n"; }
  const Run r = progd("generate --options-file " + quoted(dir.path() / "gen.toml") + " --out " +
                          quoted(dir.path() / "d") + " --cases 2",
                      dir.path() / "log");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  const nlohmann::json manifest = progd_test::read_json(dir.path() / "d" / "synthetic_manifest.json");
  CHECK(manifest["cases"] == 2);
  CHECK(manifest["seed"] == 5);
  CHECK(fs::exists(dir.path() / "d" / "maps" / "SYN_Roundabout.osm"));
  CHECK(!fs::exists(dir.path() / "d" / "val"));
}

TEST_CASE("progd plot and predict refuse bad arguments before writing anything") {
  dyngraph::testing::ScratchDir dir("progd-plot-args");
  const fs::path data = dyngraph::testing::test_source_dir() / "submission" / "data" / "TestMerge_val.csv";
  Run r = progd("predict --model kinematic --data " + quoted(data) + " --out " + quoted(dir.path() / "pred"),
                dir.path() / "log");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  const std::string plot = "plot --data " + quoted(data) + " --case 2 --pred " +
                           quoted(dir.path() / "pred" / "TestMerge_sub.csv") + " --out " + quoted(dir.path() / "f.svg") +
                           " --graph-out " + quoted(dir.path() / "g.svg") + " ";
  struct Bad {
    std::string args, message;
  };
  const std::vector<Bad> cases = {
      {"--modes 0", "--modes: expects an integer in [1, 100], got '0'"},
      {"--modes -1", "--modes: expects an integer in [1, 100], got '-1'"},
      {"--interval 0", "--interval: expects an integer in [1, 1000], got '0'"},
      {"--graph-mode 7", "--graph-mode 7: the prediction has 6 mode(s)"},
      {"--model " + quoted(dir.path()), "give --pred or --model, not both"},
  };
  for (const Bad& b : cases) {
    CAPTURE(b.args);
    r = progd(plot + b.args, dir.path() / "log");
    CHECK(r.status == 2);
    CHECK_MESSAGE(r.output.find(b.message) != std::string::npos, r.output);
    CHECK(!fs::exists(dir.path() / "f.svg"));
    CHECK(!fs::exists(dir.path() / "g.svg"));
  }
  // `--name=` is an empty value: here "no prediction" (the default of --pred), so the figure has no modes.
  r = progd("plot --data " + quoted(data) + " --case 2 --pred= --out " + quoted(dir.path() / "f0.svg"), dir.path() / "log");
  CHECK_MESSAGE(r.status == 0, r.output);
  CHECK(fs::exists(dir.path() / "f0.svg"));
  r = progd("plot --data " + quoted(data) + " --case 2 --out " + quoted(dir.path() / "f.svg") + " --graph-out " +
                quoted(dir.path() / "g.svg"),
            dir.path() / "log");
  CHECK(r.status == 2);
  CHECK(r.output.find("--graph-out needs --pred or --model") != std::string::npos);
  CHECK(!fs::exists(dir.path() / "f.svg"));

  for (const std::string bad : {"--modes 7", "--modes 0", "--threads -1", "--format csv", "--out \"\""}) {
    CAPTURE(bad);
    r = progd("predict --model kinematic --data " + quoted(data) + " --out " + quoted(dir.path() / "p2") + " " + bad,
              dir.path() / "log");
    CHECK(r.status == 2);
    CHECK(!fs::exists(dir.path() / "p2"));
  }
  r = progd("eval --data " + quoted(data) + " --model " + quoted(dir.path() / "pred"), dir.path() / "log");
  CHECK(r.status == 2);
  CHECK(r.output.find("is not a training run folder (no config.json") != std::string::npos);
  r = progd("eval --data " + quoted(data) + " --model " + quoted(dir.path() / "missing"), dir.path() / "log");
  CHECK(r.status == 2);
  CHECK(r.output.find("unknown --model") != std::string::npos);
}
