// progd generate: write the synthetic traffic data set in the INTERACTION v1.2 layout.
#include <chrono>
#include <iostream>
#include <string>
#include <vector>

#include "cli/args.hpp"
#include "cli/command.hpp"
#include "dyngraph/forecast/synthetic/dataset.hpp"

namespace {

using namespace dyngraph::forecast::synthetic;

int run(const std::vector<std::string>& argv) {
  progd::cli::Args args(
      "progd generate --out DIR --cases N --seed S [--kinds intersection,roundabout,merge,lanechange,crosswalk]\n"
      "                      [--split-val FRACTION] [--split-test FRACTION]",
      "Simulates synthetic traffic and writes it as an INTERACTION v1.2 multi-agent data set: DIR/maps/<Name>.osm\n"
      "(lanelet2), DIR/train/<Name>_train.csv, DIR/val/<Name>_val.csv, optionally DIR/test_multi-agent/<Name>_obs.csv,\n"
      "and DIR/synthetic_manifest.json. N cases of 4 s (10 observed + 30 future steps at 10 Hz) in total, shared\n"
      "evenly by the kinds; each kind's share is split into val/test/train by the fractions. The same options write\n"
      "byte-identical files. See docs/synthetic.md.");
  args.option("out", "output directory (created if missing; files of the same names are replaced)")
      .option("cases", "total number of cases over all kinds and splits")
      .option("seed", "random seed (unsigned 64-bit integer)")
      .list("kinds", "map kinds to generate (default: all five)")
      .option("split-val", "fraction of each kind's cases written to val/", "0.2")
      .option("split-test", "fraction written to test_multi-agent/ as _obs files (observed second, roles)", "0");
  if (!args.parse(argv)) return 0;
  DatasetOptions o;
  const long long cases = args.get_int("cases");
  if (cases < 1) throw progd::cli::UsageError("option --cases expects a positive integer, got " + args.get("cases"));
  o.cases = cases;
  const std::string seed = args.get("seed");
  if (seed.empty() || seed.find_first_not_of("0123456789") != std::string::npos || seed.size() > 20)
    throw progd::cli::UsageError("option --seed expects an unsigned integer, got '" + seed + "'");
  o.seed = std::stoull(seed);
  if (args.has("kinds")) {
    o.kinds.clear();
    for (const std::string& k : args.get_list("kinds")) {
      const auto kind = map_kind_from_name(k);
      if (!kind)
        throw progd::cli::UsageError("unknown kind '" + k + "' in --kinds, expected intersection, roundabout, merge, "
                                     "lanechange or crosswalk");
      o.kinds.push_back(*kind);
    }
  }
  o.val_fraction = args.get_double("split-val");
  o.test_fraction = args.get_double("split-test");
  if (!(o.val_fraction >= 0 && o.test_fraction >= 0 && o.val_fraction + o.test_fraction <= 1))
    throw progd::cli::UsageError("--split-val and --split-test must be >= 0 and sum to at most 1");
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
