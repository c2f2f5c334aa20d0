#pragma once
// Seed corpora of the fuzz targets (fuzz_targets.hpp): valid inputs from the real files in ../shared/data and
// the test fixtures, plus the same data re-encoded by the library's writers. Written at fuzz time
// (fuzz_write_seeds), never committed; the regression suite checks that every seed parses.
#include <algorithm>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "dyngraph/forecast/av2/scenario_parquet.hpp"
#include "dyngraph/forecast/baselines/constant_velocity.hpp"
#include "dyngraph/forecast/csv.hpp"
#include "dyngraph/forecast/interaction/challenge_csv.hpp"
#include "dyngraph/forecast/interaction/lanelet2_map.hpp"
#include "dyngraph/forecast/interaction/track_file.hpp"
#include "dyngraph/forecast/parquet/reader.hpp"
#include "dyngraph/forecast/parquet/writer.hpp"
#include "dyngraph/forecast/submission/av2_predictions.hpp"
#include "dyngraph/forecast/submission/interaction_submission.hpp"
#include "dyngraph/forecast/synthetic/maps.hpp"
#include "dyngraph/io/checkpoint.hpp"
#include "dyngraph/io/safetensors.hpp"
#include "dyngraph/util/atomic_file.hpp"
#include "fuzz/fuzz_targets.hpp"
#include "test_support.hpp"

namespace dyngraph::fuzzing {

namespace detail {

// The real data files and the test fixtures (test_support.hpp).
inline std::filesystem::path data_file(const std::string& relative) {
  return dyngraph::testing::data_dir() / relative;
}
inline std::filesystem::path fixture_file(const std::string& relative) {
  return dyngraph::testing::test_source_dir() / relative;
}

inline const std::string kTrackFile = "interaction/recorded_trackfiles/.TestScenarioForScripts/vehicle_tracks_000.csv";
inline const std::string kOsmFile = "interaction/maps/.TestScenarioForScripts.osm";
inline const std::string kAv2Dir = "av2/forecasting_scenarios/0a1e6f0a-1817-4a98-b02e-db8c9327d151/";
inline const std::string kAv2Scenario = kAv2Dir + "scenario_0a1e6f0a-1817-4a98-b02e-db8c9327d151.parquet";
inline const std::string kAv2Map = kAv2Dir + "log_map_archive_0a1e6f0a-1817-4a98-b02e-db8c9327d151.json";
inline const std::string kChallengeFixture = "submission/data/TestMerge_val.csv";

inline void write_seed(const std::filesystem::path& dir, const std::string& name, std::string_view bytes) {
  std::filesystem::create_directories(dir);
  write_file_atomically(dir / name, bytes);
}

inline std::vector<fc::Prediction> constant_velocity(std::span<const fc::Scenario> cases) {
  std::vector<fc::Prediction> out;
  for (const fc::Scenario& s : cases) out.push_back(fc::ConstantVelocityPredictor().predict(s));
  return out;
}

inline void seed_challenge(const std::filesystem::path& dir) {
  write_seed(dir, "fixture_val.csv", fc::read_text_file(fixture_file(kChallengeFixture)));
  const auto cases = fc::interaction::cut_into_cases(fc::interaction::read_track_file(data_file(kTrackFile)));
  write_seed(dir, "recorded_train.csv", fc::interaction::format_challenge_csv(cases, fc::interaction::ChallengeKind::TrainVal));
}

inline void seed_tracks(const std::filesystem::path& dir) {
  const std::string text = fc::read_text_file(data_file(kTrackFile));
  write_seed(dir, "vehicle_tracks.csv", text);
  // The same motion as pedestrian/bicycle tracks, in the pedestrian file layout.
  auto tracks = fc::interaction::parse_track_file(text, kTrackFile);
  for (fc::interaction::RecordedTrack& t : tracks) t.type = fc::AgentType::PedestrianOrBicycle;
  write_seed(dir, "pedestrian_layout.csv",
             fc::interaction::format_track_file(tracks, fc::interaction::TrackFileKind::Pedestrian));
}

inline void seed_submission(const std::filesystem::path& dir) {
  const auto cases = fc::interaction::read_challenge_csv(fixture_file(kChallengeFixture)).cases;
  write_seed(dir, "constant_velocity_sub.csv", fc::format_interaction_submission(cases, constant_velocity(cases)));
}

inline void seed_lanelet2(const std::filesystem::path& dir) {
  write_seed(dir, "recorded.osm", fc::read_text_file(data_file(kOsmFile)));
  for (const fc::synthetic::MapKind kind : fc::synthetic::kAllMapKinds)
    write_seed(dir, fc::synthetic::map_name(kind) + ".osm",
               fc::interaction::format_lanelet2_osm(fc::synthetic::make_map(kind).map));
}

inline void seed_parquet(const std::filesystem::path& dir) {
  const std::string bytes = fc::read_text_file(data_file(kAv2Scenario));
  write_seed(dir, "av2_scenario.parquet", bytes);
  // Its first 300 rows (small inputs fuzz fast) in every codec the writer offers, once with V1 plain pages and
  // once with V2 dictionary pages, in several pages and row groups.
  fc::parquet::Table table = fc::parquet::read_parquet_bytes(bytes, kAv2Scenario);
  table.num_rows = std::min<Index>(table.num_rows, 300);
  for (fc::parquet::Column& c : table.columns) {
    c.valid.resize(static_cast<std::size_t>(table.num_rows));
    std::visit([&](auto& v) { v.resize(static_cast<std::size_t>(table.num_rows)); }, c.values);
  }
  using fc::parquet::Codec;
  for (const Codec codec : {Codec::Uncompressed, Codec::Snappy, Codec::Gzip, Codec::Zstd})
    for (const bool v2_dictionary : {false, true}) {
      fc::parquet::WriteOptions o;
      o.codec = codec;
      o.page_version = v2_dictionary ? fc::parquet::PageVersion::V2 : fc::parquet::PageVersion::V1;
      o.dictionary = v2_dictionary;
      o.row_group_rows = 200;
      o.page_rows = 64;
      write_seed(dir, "codec" + std::to_string(static_cast<int>(codec)) + (v2_dictionary ? "_v2_dict" : "_v1") + ".parquet",
                 fc::parquet::write_parquet_bytes(table, o));
    }
}

inline void seed_av2_scenario(const std::filesystem::path& dir) {
  write_seed(dir, "scenario.parquet", fc::read_text_file(data_file(kAv2Scenario)));
}

inline void seed_av2_map(const std::filesystem::path& dir) {
  write_seed(dir, "log_map_archive.json", fc::read_text_file(data_file(kAv2Map)));
}

inline void seed_av2_predictions(const std::filesystem::path& dir) {
  const std::vector<fc::Scenario> cases{fc::av2::read_scenario(data_file(kAv2Scenario))};
  write_seed(dir, "constant_velocity.json", fc::av2_predictions_json(cases, constant_velocity(cases)).dump());
}

inline void seed_safetensors(const std::filesystem::path& dir) {
  io::TensorFile f;
  RowMatrix<float> w(2, 3);
  w << 1.5f, -2.0f, 0.25f, 3.0f, 1e-3f, -7.0f;
  f.tensors["layer.weight"] = io::Tensor::from_matrix(w);
  const RowMatrix<double> b = RowMatrix<double>::Constant(1, 3, 0.5);
  f.tensors["layer.bias"] = io::Tensor::from_matrix(b);
  f.tensors["counts"] = io::Tensor::from_values<std::int64_t>({2, 2, 1}, std::vector<std::int64_t>{1, -2, 3, 1 << 20});
  f.tensors["scalar"] = io::Tensor::from_values<std::int64_t>({}, std::vector<std::int64_t>{42});
  f.tensors["empty"] = io::Tensor::from_values<float>({0, 4}, std::vector<float>{});
  f.metadata["format"] = "pt";
  write_seed(dir, "mixed.safetensors", io::encode_safetensors(f));
}

inline void seed_checkpoint(const std::filesystem::path& dir) {
  CheckpointModel m;
  for (ad::Parameter<float>& p : m.store) p.grad = RowMatrix<float>::Constant(p.value.rows(), p.value.cols(), 0.1f);
  m.adam.step(m.store);
  std::filesystem::create_directories(dir);
  io::save_checkpoint(dir / "adam_step1.safetensors", m.store, &m.adam, {{{"hidden", 3}}, 1, 0});
}

struct Seeds {
  std::string_view target;
  void (*write)(const std::filesystem::path& dir);
};
inline constexpr Seeds kSeeds[] = {
    {"challenge_csv", seed_challenge},     {"track_csv", seed_tracks},
    {"submission_csv", seed_submission},   {"lanelet2_osm", seed_lanelet2},
    {"parquet", seed_parquet},             {"av2_scenario", seed_av2_scenario},
    {"av2_map", seed_av2_map},             {"av2_predictions", seed_av2_predictions},
    {"safetensors", seed_safetensors},     {"checkpoint", seed_checkpoint},
};

}  // namespace detail

/// Writes the seeds of `target` into `dir` (created if needed). Throws std::invalid_argument if the target has
/// no seeds, dyngraph::Error if a data file cannot be read or a seed cannot be written.
inline void write_seeds(const FuzzTarget& target, const std::filesystem::path& dir) {
  for (const detail::Seeds& s : detail::kSeeds)
    if (s.target == target.name) return s.write(dir);
  throw std::invalid_argument("fuzz target '" + std::string(target.name) + "' has no seeds");
}

}  // namespace dyngraph::fuzzing
