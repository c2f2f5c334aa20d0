// The data-set loader: map lookup by location, the real INTERACTION recording and AV2 scenario with their
// maps, a generated synthetic data set (maps shared per location), and the missing-map errors.
#include <doctest/doctest.h>

#include <filesystem>
#include <set>
#include <string>

#include "dyngraph/forecast/dataset_loader.hpp"
#include "dyngraph/forecast/scene_inputs.hpp"
#include "dyngraph/forecast/synthetic/dataset.hpp"
#include "dyngraph/util/atomic_file.hpp"
#include "test_support.hpp"

using namespace dyngraph;
using namespace dyngraph::forecast;
namespace fs = std::filesystem;

namespace {

void touch(const fs::path& p) {
  fs::create_directories(p.parent_path());
  write_file_atomically(p, "");
}

std::string load_error(const fs::path& data, DatasetFormat format) {
  try {
    load_scenarios(data, format);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("find_lanelet2_map looks in maps/ of the data's directory, then of each ancestor") {
  testing::ScratchDir dir("map-lookup");
  const fs::path root = dir.path();
  touch(root / "maps/X.osm");
  touch(root / "a/b/maps/X.osm");
  touch(root / "a/b/c/X_train.csv");
  CHECK(find_lanelet2_map(root / "a/b/c/X_train.csv", "X") == fs::absolute(root / "a/b/maps/X.osm"));
  CHECK(find_lanelet2_map(root / "a/b", "X") == fs::absolute(root / "a/b/maps/X.osm"));
  CHECK(find_lanelet2_map(root / "a", "X") == fs::absolute(root / "maps/X.osm"));
  CHECK_FALSE(find_lanelet2_map(root / "a/b/c/X_train.csv", "Y").has_value());
}

TEST_CASE("the real INTERACTION recording loads with its map from interaction/maps") {
  const fs::path root = testing::data_dir() / "interaction";
  const std::vector<Scenario> all = load_scenarios(root, DatasetFormat::interaction);
  REQUIRE(all.size() == 2);  // the recording gives two 4 s cases
  CHECK(all[0].id == "000_1");
  CHECK(all[1].id == "000_2");
  CHECK(all[0].location == ".TestScenarioForScripts");
  REQUIRE(all[0].map != nullptr);
  CHECK(all[0].map->name == ".TestScenarioForScripts");
  CHECK(all[0].map->lanes.size() == 2);
  CHECK(all[0].map == all[1].map);  // read once, shared
  const auto one =
      load_scenarios(root / "recorded_trackfiles/.TestScenarioForScripts/vehicle_tracks_000.csv", DatasetFormat::interaction);
  REQUIRE(one.size() == 2);
  CHECK(one[1].agents.size() == all[1].agents.size());
}

TEST_CASE("a generated synthetic data set loads with one shared map per location") {
  testing::ScratchDir dir("loader-synthetic");
  synthetic::DatasetOptions o;
  o.cases = 9;
  o.kinds = {synthetic::MapKind::Merge, synthetic::MapKind::Roundabout, synthetic::MapKind::Crosswalk};
  o.val_fraction = 1.0 / 3.0;
  o.test_fraction = 1.0 / 3.0;
  synthetic::write_dataset(dir.path(), o);
  const std::vector<Scenario> all = load_scenarios(dir.path(), DatasetFormat::interaction);
  CHECK(all.size() == 9);
  std::set<const LaneMap*> maps;
  for (const Scenario& s : all) {
    REQUIRE(s.map != nullptr);
    CHECK(s.map->name == s.location);
    maps.insert(s.map.get());
  }
  CHECK(maps.size() == 3);
  // Every case, test cases (observed second only) included, goes through make_scene_inputs on its map.
  LaneGraphCache cache;
  Index with_candidates = 0, without_future = 0;
  for (const Scenario& s : all) {
    const SceneInputs in = make_scene_inputs(s, cache, {});
    CHECK(in.history.allFinite());
    CHECK(in.lanes.num_nodes() > 0);
    CHECK(in.candidates.num_lists() == static_cast<Index>(in.agents.size()));
    with_candidates += in.candidates.indices.empty() ? 0 : 1;
    without_future += in.has_future() ? 0 : 1;
  }
  CHECK(cache.size() == 3);
  CHECK(with_candidates == 9);
  CHECK(without_future == 3);  // the three _obs cases
  // One split folder alone finds the maps one level up.
  const std::vector<Scenario> val = load_scenarios(dir.path() / "val", DatasetFormat::interaction);
  CHECK(val.size() == 3);
  for (const Scenario& s : val) CHECK(s.map != nullptr);

  // The same CSV without a maps/ folder: the error names the CSV and where it looked.
  testing::ScratchDir bare("loader-no-map");
  const fs::path csv = *fs::directory_iterator(dir.path() / "val");
  fs::copy_file(csv, bare.path() / csv.filename());
  const std::string e = load_error(bare.path(), DatasetFormat::interaction);
  CHECK(e.find(csv.filename().string()) != std::string::npos);
  CHECK(e.find("maps/SYN_") != std::string::npos);
  CHECK(e.find(fs::absolute(bare.path()).lexically_normal().string()) != std::string::npos);
  CHECK_THROWS_AS(load_scenarios(bare.path() / "nothing", DatasetFormat::interaction), Error);
}

TEST_CASE("the real AV2 scenario loads with its log map; a parquet without its directory is an error") {
  const std::string id = "0a1e6f0a-1817-4a98-b02e-db8c9327d151";
  const fs::path root = testing::data_dir() / "av2/forecasting_scenarios";
  const std::vector<Scenario> all = load_scenarios(root, DatasetFormat::av2);
  REQUIRE(all.size() == 1);
  CHECK(all[0].id == id);
  REQUIRE(all[0].map != nullptr);
  CHECK(!all[0].map->lanes.empty());
  const fs::path parquet = root / id / ("scenario_" + id + ".parquet");
  const auto one = load_scenarios(parquet, DatasetFormat::av2);
  REQUIRE(one.size() == 1);
  CHECK(one[0].map != nullptr);
  testing::ScratchDir bare("loader-av2");
  fs::copy_file(parquet, bare.path() / parquet.filename());
  const std::string e = load_error(bare.path() / parquet.filename(), DatasetFormat::av2);
  CHECK(e.find(parquet.filename().string()) != std::string::npos);
  CHECK(e.find("log_map_archive") != std::string::npos);
}

TEST_CASE("docs example: model inputs of a data set, and a prediction back in the dataset frame") {
  testing::ScratchDir dir("loader-docs");
  synthetic::write_dataset(dir.path(), {.cases = 4, .kinds = {synthetic::MapKind::Merge}, .val_fraction = 0.5});
  // [model_inputs]
  const std::vector<Scenario> cases = load_scenarios(dir.path(), DatasetFormat::interaction);
  LaneGraphCache lane_graphs;  // one lane graph per map, transformed into each case's scene frame
  std::vector<Prediction> predictions;
  for (const Scenario& sc : cases) {
    const SceneInputs in = make_scene_inputs(sc, lane_graphs, {});
    // A stand-in model with one mode: every target stays at its present position (scene frame).
    const Index T = in.split.future_steps;
    Coordinates modes(static_cast<Index>(in.targets.size()) * T, 2);
    for (std::size_t n = 0; n < in.targets.size(); ++n)
      modes.middleRows(static_cast<Index>(n) * T, T).rowwise() = in.present.row(in.targets[n]);
    predictions.push_back(to_prediction(in, modes, Eigen::VectorXd::Ones(1)));  // dataset frame
  }
  // [model_inputs]
  REQUIRE(predictions.size() == 4);
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const Prediction& p = predictions[c];
    p.validate(&cases[c]);
    for (Index n = 0; n < p.num_agents(); ++n) {
      const Agent& a = cases[c].agents[static_cast<std::size_t>(p.agents[static_cast<std::size_t>(n)])];
      REQUIRE(a.is_valid(9));
      CHECK(std::abs(p.x(0, n, 29) - a.at(9).x) < 1e-9);
      CHECK(std::abs(p.y(0, n, 29) - a.at(9).y) < 1e-9);
    }
  }
}
