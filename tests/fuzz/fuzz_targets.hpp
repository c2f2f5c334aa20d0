#pragma once
// The fuzz targets: one per reader, each handing raw bytes to the reader's in-memory entry point (and to what
// a caller does next with the result: a lane graph, a round trip through the writer, cutting into cases).
// Shared by the libFuzzer programs (tests/fuzz/targets/, built with clang by ./dev fuzz) and the regression
// suite (tests/fuzz/test_fuzz_regressions.cpp, built by every test build), so a crasher found by the one
// replays through exactly the same code in the other. Their seed corpora are in fuzz_seeds.hpp.
//
// Contract of a target: its input either parses or makes the reader throw dyngraph::InputError. Any other
// exception, a crash, a sanitizer report, a leak or an allocation beyond the fuzzer's memory limit is a
// finding. Every function here is single-threaded and keeps no state between calls.
#include <algorithm>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

#include "dyngraph/forecast/av2/scenario_parquet.hpp"
#include "dyngraph/forecast/av2/static_map.hpp"
#include "dyngraph/forecast/interaction/challenge_csv.hpp"
#include "dyngraph/forecast/interaction/lanelet2_map.hpp"
#include "dyngraph/forecast/interaction/track_file.hpp"
#include "dyngraph/forecast/lane_graph.hpp"
#include "dyngraph/forecast/parquet/reader.hpp"
#include "dyngraph/forecast/submission/av2_predictions.hpp"
#include "dyngraph/forecast/submission/interaction_submission.hpp"
#include "dyngraph/io/checkpoint.hpp"
#include "dyngraph/io/safetensors.hpp"
#include "dyngraph/optim/adam.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph::fuzzing {

/// One reader under fuzzing.
struct FuzzTarget {
  std::string_view name;                  ///< program fuzz_<name>, tests/fuzz/regressions/<name>/
  void (*parse)(std::string_view bytes);  ///< throws InputError for input it refuses
};

/// The model the checkpoint target restores into: two parameters and Adam (its seeds are saved from it).
struct CheckpointModel {
  ad::ParameterStore<float> store;
  optim::Adam<float> adam;
  CheckpointModel() {
    store.add("layer.weight", RowMatrix<float>::Constant(2, 3, 0.5f));
    store.add("layer.bias", RowMatrix<float>::Zero(1, 3));
  }
};

namespace detail {

namespace fc = dyngraph::forecast;

inline void parse_challenge(std::string_view bytes) {
  const auto csv = fc::interaction::parse_challenge_csv(bytes, "fuzz_val.csv", "fuzz");
  fc::interaction::format_challenge_csv(csv.cases, csv.kind);
}
inline void parse_tracks(std::string_view bytes) {
  fc::interaction::cut_into_cases(fc::interaction::parse_track_file(bytes, "vehicle_tracks_000.csv"));
}
inline void parse_submission(std::string_view bytes) { fc::parse_interaction_submission(bytes, "fuzz_sub.csv"); }
inline void parse_lanelet2(std::string_view bytes) {
  fc::build_lane_graph(fc::interaction::parse_lanelet2_osm(bytes, "fuzz.osm", "fuzz"));
}
inline void parse_parquet(std::string_view bytes) { fc::parquet::read_parquet_bytes(bytes, "fuzz.parquet"); }
inline void parse_av2_scenario(std::string_view bytes) { fc::av2::parse_scenario(bytes, "scenario_fuzz.parquet"); }
inline void parse_av2_map(std::string_view bytes) {
  fc::build_lane_graph(fc::av2::parse_map(bytes, "log_map_archive_fuzz.json", "fuzz"));
}
inline void parse_av2_predictions(std::string_view bytes) { fc::parse_av2_predictions(bytes, "fuzz_predictions.json"); }
// Decodes, then reads every tensor as a matrix of its dtype.
inline void parse_safetensors(std::string_view bytes) {
  const io::TensorFile f = io::decode_safetensors(bytes, "fuzz.safetensors");
  for (const auto& [name, t] : f.tensors) {
    if (t.dtype() == io::DType::F32) f.matrix<float>(name);
    if (t.dtype() == io::DType::F64) f.matrix<double>(name);
    if (t.dtype() == io::DType::I64) f.matrix<std::int64_t>(name);
  }
}
inline void parse_checkpoint(std::string_view bytes) {
  CheckpointModel m;
  io::load_checkpoint(io::decode_safetensors(bytes, "fuzz_checkpoint.safetensors"), m.store, &m.adam);
}

inline constexpr FuzzTarget kTargets[] = {
    {"challenge_csv", parse_challenge},     {"track_csv", parse_tracks},
    {"submission_csv", parse_submission},   {"lanelet2_osm", parse_lanelet2},
    {"parquet", parse_parquet},             {"av2_scenario", parse_av2_scenario},
    {"av2_map", parse_av2_map},             {"av2_predictions", parse_av2_predictions},
    {"safetensors", parse_safetensors},     {"checkpoint", parse_checkpoint},
};

}  // namespace detail

/// Every fuzz target, one per reader.
inline std::span<const FuzzTarget> fuzz_targets() { return detail::kTargets; }

/// The target called `name`. Throws std::invalid_argument for an unknown name.
inline const FuzzTarget& fuzz_target(std::string_view name) {
  const auto targets = fuzz_targets();
  const auto it = std::find_if(targets.begin(), targets.end(), [&](const FuzzTarget& t) { return t.name == name; });
  if (it == targets.end()) throw std::invalid_argument("no fuzz target named '" + std::string(name) + "'");
  return *it;
}

/// Runs `target` on `bytes`: true if the input parsed, false if the reader refused it with InputError. Any
/// other exception propagates (a finding).
inline bool accepts(const FuzzTarget& target, std::string_view bytes) {
  try {
    target.parse(bytes);
    return true;
  } catch (const InputError&) {
    return false;
  }
}

}  // namespace dyngraph::fuzzing
