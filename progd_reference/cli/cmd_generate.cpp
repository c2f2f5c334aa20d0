// progd generate: write the synthetic traffic data set in the INTERACTION v1.2 layout.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "cli/args.hpp"
#include "cli/command.hpp"
#include "dyngraph/forecast/synthetic/dataset.hpp"

namespace progd::cli::cmd_generate {
namespace {

using namespace dyngraph::forecast::synthetic;

/// Most cases one run writes: a kind's split is generated in memory before it is written (1000 cases take about
/// 44 MB of CSV), so this bounds memory at a few GB.
constexpr long long kMaxCases = 100000;

/// The output directory, checked before anything is written: a missing or empty directory is used as it is; a
/// non-empty one only with --force, and only if it is an earlier `progd generate` output (it holds
/// synthetic_manifest.json), which is then removed so that no stale file survives.
void prepare_output_directory(const std::filesystem::path& out, bool force) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(out, ec)) return;
  if (!fs::is_directory(out, ec)) throw progd::cli::UsageError("--out " + out.string() + " exists and is not a directory");
  if (fs::is_empty(out, ec)) return;
  if (!force)
    throw progd::cli::UsageError("--out " + out.string() +
                                 " is not empty; give --force to replace an earlier generated data set");
  if (!fs::is_regular_file(out / "synthetic_manifest.json", ec))
    throw progd::cli::UsageError("--out " + out.string() +
                                 " is not empty and holds no synthetic_manifest.json; --force only replaces a directory "
                                 "written by progd generate");
  for (const fs::directory_entry& e : fs::directory_iterator(out)) fs::remove_all(e.path());
}

int run(const std::vector<std::string>& argv) {
  progd::cli::Args args(
      "progd generate --out DIR --cases N --seed S [--kinds intersection,roundabout,merge,lanechange,crosswalk]\n"
      "                      [--split-val FRACTION] [--split-test FRACTION] [--force]",
      "Simulates synthetic traffic and writes it as an INTERACTION v1.2 multi-agent data set: DIR/maps/<Name>.osm\n"
      "(lanelet2), DIR/train/<Name>_train.csv, DIR/val/<Name>_val.csv, optionally DIR/test_multi-agent/<Name>_obs.csv,\n"
      "and DIR/synthetic_manifest.json. N cases of 4 s (10 observed + 30 future steps at 10 Hz) in total, shared\n"
      "evenly by the kinds; each kind's share is split into val/test/train by the fractions. The same options write\n"
      "byte-identical files. Every option is checked before anything is written. See docs/synthetic.md.");
  args.option("out", "output directory: missing or empty (or an earlier generated data set with --force)")
      .integer("cases", "total number of cases over all kinds and splits", {1, kMaxCases})
      .unsigned_integer("seed", "random seed")
      .list("kinds", "distinct map kinds to generate (default: all five)")
      .number("split-val", "fraction of each kind's cases written to val/", {0, 1}, 0.2)
      .number("split-test", "fraction written to test_multi-agent/ as _obs files (observed second, roles)", {0, 1}, 0.0)
      .flag("force", "replace the contents of a non-empty DIR written by an earlier progd generate");
  if (!args.parse(argv)) return 0;
  DatasetOptions o;
  o.cases = args.get_int("cases");
  o.seed = args.get_unsigned("seed");
  if (args.has("kinds")) {
    o.kinds.clear();
    for (const std::string& k : args.get_list("kinds")) {
      const auto kind = map_kind_from_name(k);
      if (!kind)
        throw progd::cli::UsageError("unknown kind '" + k + "' in --kinds, expected intersection, roundabout, merge, "
                                     "lanechange or crosswalk");
      if (std::find(o.kinds.begin(), o.kinds.end(), *kind) != o.kinds.end())
        throw progd::cli::UsageError("kind '" + k + "' is given twice in --kinds");
      o.kinds.push_back(*kind);
    }
    if (o.kinds.empty()) throw progd::cli::UsageError("--kinds names no map kind");
  }
  o.val_fraction = args.get_double("split-val");
  o.test_fraction = args.get_double("split-test");
  if (!(o.val_fraction + o.test_fraction <= 1))
    throw progd::cli::UsageError("--split-val and --split-test must sum to at most 1");
  prepare_output_directory(args.get("out"), args.flag_set("force"));
  const auto start = std::chrono::steady_clock::now();
  const auto files = write_dataset(args.get("out"), o);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  dyngraph::Index total = 0;
  for (const WrittenFile& f : files) {
    std::cout << "wrote " << (std::filesystem::path(args.get("out")) / f.path).string();
    if (f.cases > 0) std::cout << " (" << f.cases << " cases)";
    std::cout << "\n";
    total += f.cases;
  }
  std::cout << "generated " << total << " cases of " << o.kinds.size() << " map kind(s) in " << seconds << " s\n";
  return 0;
}

const progd::cli::Registration reg{{"generate", "write the synthetic traffic data set (INTERACTION layout)", run}};

}  // namespace
}  // namespace progd::cli::cmd_generate
