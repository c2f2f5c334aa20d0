#pragma once
/// \file
/// Writes the synthetic data set to disk in the INTERACTION v1.2 multi-agent layout, through the INTERACTION
/// writers (so training always goes through the real loaders):
///   DIR/maps/<Name>.osm                      lanelet2 map of each kind (write_lanelet2_osm, UTM origin (0, 0))
///   DIR/train/<Name>_train.csv               train cases (write_challenge_csv, TrainVal)
///   DIR/val/<Name>_val.csv                   validation cases
///   DIR/test_multi-agent/<Name>_obs.csv      test cases, observed second only, with interesting_agent and
///                                            track_to_predict (only when test_fraction > 0)
///   DIR/synthetic_manifest.json              what was generated (seed, kinds, counts per file)
/// <Name> is map_name(kind), e.g. SYN_Roundabout. `cases` is the total over the kinds, shared out evenly (the
/// first kinds get one more when it does not divide); each kind's cases split into val, test and train by the
/// fractions (rounded); a split without cases gets no file. Train, val and test of a kind come from different runs (their own seed streams), so no
/// window is shared between splits. Same options -> byte-identical files. Every file is written with
/// write_file_atomically. Not thread-safe on one directory.

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "dyngraph/forecast/interaction/challenge_csv.hpp"
#include "dyngraph/forecast/interaction/lanelet2_map.hpp"
#include "dyngraph/forecast/synthetic/cases.hpp"
#include "dyngraph/forecast/synthetic/maps.hpp"
#include "dyngraph/util/atomic_file.hpp"
#include "dyngraph/util/compiled_functions.hpp"

namespace dyngraph::forecast::synthetic {

/// What to generate.
struct DatasetOptions {
  Index cases = 1000;           ///< total over all kinds and splits
  std::uint64_t seed = 1;
  std::vector<MapKind> kinds{kAllMapKinds.begin(), kAllMapKinds.end()};
  double val_fraction = 0.2;    ///< share of each kind's cases written to val/
  double test_fraction = 0.0;   ///< share written to test_multi-agent/ as _obs files
};

/// One written file and how many cases it holds (0 for maps).
struct WrittenFile {
  std::filesystem::path path;  ///< relative to the data set directory
  Index cases = 0;
};

/// Split names, seed stream ids and folder names.
enum class Split { Train = 0, Val = 1, Test = 2 };

/// Cases per kind (position in options.kinds) and split, as write_dataset shares them out.
DYNGRAPH_DECL std::vector<std::array<Index, 3>> split_counts(const DatasetOptions& o)
#if DYNGRAPH_FUNCTION_BODIES
{
  if (o.kinds.empty()) throw Error("synthetic data set: no map kinds");
  if (o.cases < 0) throw Error("synthetic data set: negative case count");
  if (!(o.val_fraction >= 0 && o.test_fraction >= 0 && o.val_fraction + o.test_fraction <= 1))
    throw Error("synthetic data set: val and test fractions must be >= 0 and sum to at most 1");
  const auto k = static_cast<Index>(o.kinds.size());
  std::vector<std::array<Index, 3>> out;
  for (Index i = 0; i < k; ++i) {
    const Index n = o.cases / k + (i < o.cases % k ? 1 : 0);
    const auto val = static_cast<Index>(std::llround(static_cast<double>(n) * o.val_fraction));
    const auto test = std::min(n - val, static_cast<Index>(std::llround(static_cast<double>(n) * o.test_fraction)));
    out.push_back({n - val - test, val, test});
  }
  return out;
}
#else
;
#endif

/// The cases of one kind and split, as write_dataset writes them (map attached). Deterministic in
/// (kind, split, seed, count): the stream depends on the kind itself, not on which other kinds are generated.
inline std::vector<Scenario> generate_split(MapKind kind, Split split, std::uint64_t seed, Index count,
                                            const RoadNetwork& net, std::shared_ptr<const LaneMap> map) {
  const std::uint64_t stream = derive_seed(seed, 0x4B494E44 + static_cast<std::uint64_t>(kind), static_cast<std::uint64_t>(split));
  return generate_cases(net, std::move(map), stream, count, default_case_options(kind));
}

/// Generates and writes the data set into `dir` (created if missing; existing files of the same names are
/// replaced). Returns the files written, maps first.
DYNGRAPH_DECL std::vector<WrittenFile> write_dataset(const std::filesystem::path& dir, const DatasetOptions& o)
#if DYNGRAPH_FUNCTION_BODIES
{
  const auto counts = split_counts(o);
  std::vector<WrittenFile> files;
  nlohmann::json manifest = {{"generator", "dyngraph synthetic traffic"}, {"seed", o.seed}, {"cases", o.cases},
                             {"val_fraction", o.val_fraction}, {"test_fraction", o.test_fraction}};
  for (std::size_t i = 0; i < o.kinds.size(); ++i) {
    const MapKind kind = o.kinds[i];
    const std::string name = map_name(kind);
    const RoadNetwork net = make_map(kind);
    const auto map = std::make_shared<const LaneMap>(net.map);
    const std::filesystem::path osm = std::filesystem::path("maps") / (name + ".osm");
    interaction::write_lanelet2_osm(dir / osm, net.map);
    files.push_back({osm, 0});
    nlohmann::json entry = {{"kind", std::string(kind_name(kind))}, {"map", osm.string()}};
    const char* folders[3] = {"train", "val", "test_multi-agent"};
    const char* suffixes[3] = {"_train.csv", "_val.csv", "_obs.csv"};
    for (int s = 0; s < 3; ++s) {
      const Index n = counts[i][static_cast<std::size_t>(s)];
      if (n == 0) continue;  // no empty files (no test folder unless asked for)
      const auto cases = generate_split(kind, static_cast<Split>(s), o.seed, n, net, map);
      const std::filesystem::path rel = std::filesystem::path(folders[s]) / (name + suffixes[s]);
      interaction::write_challenge_csv(dir / rel, cases,
                                       s == 2 ? interaction::ChallengeKind::Test : interaction::ChallengeKind::TrainVal);
      files.push_back({rel, n});
      entry[folders[s]] = {{"file", rel.string()}, {"cases", n}};
    }
    manifest["kinds"].push_back(entry);
  }
  write_file_atomically(dir / "synthetic_manifest.json", manifest.dump(2) + "\n");
  files.push_back({"synthetic_manifest.json", 0});
  return files;
}
#else
;
#endif

}  // namespace dyngraph::forecast::synthetic
