// ProgD training on top of dyngraph::train::fit: the preprocessing cache, bad data files, the NaN guard, and a
// few steps on the real INTERACTION and AV2 fixtures.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "progd_fixtures.hpp"
#include "test_support.hpp"

using namespace progd;
namespace fc = dyngraph::forecast;
namespace fs = std::filesystem;

namespace {

// The real INTERACTION fixture copied into `dir` (recording + map, the release layout), so tests may edit it.
fs::path copy_interaction_fixture(const fs::path& dir) {
  const fs::path src = dyngraph::testing::data_dir() / "interaction";
  fs::copy(src, dir / "interaction", fs::copy_options::recursive);
  return dir / "interaction";
}

TrainingDataOptions quiet(const fs::path& cache, std::ostream& messages) {
  TrainingDataOptions o;
  o.cache_dir = cache;
  o.messages = &messages;
  o.threads = 2;
  return o;
}

dyngraph::train::TrainOptions few_steps(const fs::path& run, std::int64_t steps) {
  dyngraph::train::TrainOptions o;
  o.run_dir = run;
  o.max_steps = steps;
  o.epochs = 0;
  o.batch_size = 2;
  o.threads = 2;
  o.progress = dyngraph::train::ProgressMode::off;
  return o;
}

void check_same_scenes(const PreprocessedData& a, const PreprocessedData& b) {
  REQUIRE(a.scenes.size() == b.scenes.size());
  for (std::size_t i = 0; i < a.scenes.size(); ++i) {
    const fc::SceneInputs &x = a.scenes[i], &y = b.scenes[i];
    CHECK(x.scenario_id == y.scenario_id);
    CHECK(x.agents == y.agents);
    CHECK(x.targets == y.targets);
    CHECK(x.history == y.history);
    CHECK((x.history_padding == y.history_padding).all());
    CHECK(x.lanes.centers == y.lanes.centers);
    CHECK(x.lanes.lane_offsets == y.lanes.lane_offsets);
    CHECK(x.lanes.edges[1].dst == y.lanes.edges[1].dst);
    CHECK(x.candidates.indices == y.candidates.indices);
    CHECK(x.future == y.future);
    CHECK(x.frame.theta == y.frame.theta);
    CHECK(a.ground_truth[i].agents.size() == b.ground_truth[i].agents.size());
    CHECK(a.ground_truth[i].agents.back().states.back().x == b.ground_truth[i].agents.back().states.back().x);
  }
}

}  // namespace

TEST_CASE("progd training data: the preprocessing cache is reused, invalidated by a changed file, rebuilt when corrupt") {
  dyngraph::testing::ScratchDir dir("progd-cache");
  const fs::path data = copy_interaction_fixture(dir.path());
  const Config c = testing::tiny_config();
  std::ostringstream msg;
  LoadReport first, second, third, fourth;
  const PreprocessedData a = load_training_data(data, c, quiet(dir.path() / "cache", msg), &first);
  CHECK_FALSE(first.cache_hit);
  REQUIRE(fs::is_regular_file(first.cache_file));
  CHECK(a.scenes.size() == 2);  // the fixture's recording cuts into 2 cases
  const PreprocessedData b = load_training_data(data, c, quiet(dir.path() / "cache", msg), &second);
  CHECK(second.cache_hit);
  CHECK(second.cache_file == first.cache_file);
  check_same_scenes(a, b);

  // Another setting that changes the inputs, then a changed data file: new keys, so no hit.
  Config longer = c;
  longer.future_steps = 8;
  longer.steps_per_snapshot = 2;
  LoadReport other;
  load_training_data(data, longer, quiet(dir.path() / "cache", msg), &other);
  CHECK_FALSE(other.cache_hit);
  CHECK(other.cache_file != first.cache_file);
  const fs::path csv = data / "recorded_trackfiles/.TestScenarioForScripts/vehicle_tracks_000.csv";
  std::ofstream(csv, std::ios::app) << "\n";  // a trailing empty line: same cases, different bytes
  load_training_data(data, c, quiet(dir.path() / "cache", msg), &third);
  CHECK_FALSE(third.cache_hit);
  CHECK(third.cache_file != first.cache_file);

  // A damaged cache file: reported, rebuilt, and the data is the same.
  {
    std::fstream f(third.cache_file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    f.put('\x7f');
  }
  std::ostringstream rebuild;
  const PreprocessedData d = load_training_data(data, c, quiet(dir.path() / "cache", rebuild), &fourth);
  CHECK_FALSE(fourth.cache_hit);
  CHECK(rebuild.str().find(third.cache_file.string()) != std::string::npos);
  CHECK(rebuild.str().find("checksum mismatch") != std::string::npos);
  CHECK(rebuild.str().find("rebuilding") != std::string::npos);
  check_same_scenes(a, d);
  CHECK_NOTHROW(read_scene_cache(fourth.cache_file, scene_cache_key(data, fc::DatasetFormat::interaction, c)));
}

TEST_CASE("progd training data: a bad file is reported with file and line and skipped, fatal when strict") {
  dyngraph::testing::ScratchDir dir("progd-bad");
  const fs::path data = copy_interaction_fixture(dir.path());
  const fs::path bad = data / "recorded_trackfiles/.TestScenarioForScripts/vehicle_tracks_001.csv";
  {
    std::ifstream in(data / "recorded_trackfiles/.TestScenarioForScripts/vehicle_tracks_000.csv");
    std::string header, row;
    std::getline(in, header);
    std::getline(in, row);
    std::ofstream(bad) << header << "\n" << row << "\n" << "1,2,not-a-number\n";
  }
  std::ostringstream msg;
  const PreprocessedData d = load_training_data(data, testing::tiny_config(), quiet({}, msg));
  REQUIRE(d.skipped.size() == 1);
  CHECK(d.skipped[0].find(bad.string() + ":3") != std::string::npos);
  CHECK(msg.str().find("1 bad file(s) or case(s) skipped") != std::string::npos);
  CHECK(d.scenes.size() == 2);
  TrainingDataOptions strict = quiet({}, msg);
  strict.strict = true;
  try {
    load_training_data(data, testing::tiny_config(), strict);
    FAIL("strict loading accepted a bad file");
  } catch (const dyngraph::InputError& e) {
    CHECK(e.file() == bad.string());
    CHECK(e.line() == 3u);
  }
}

TEST_CASE("progd training: a few steps on the real INTERACTION and AV2 fixtures, validation metrics each epoch") {
  dyngraph::testing::ScratchDir dir("progd-train-real");
  std::ostringstream msg;
  {
    Config c = testing::tiny_config();
    c.observed_steps = 10;
    c.future_steps = 30;
    c.steps_per_snapshot = 10;
    auto [train, val] = split_held_out(
        load_training_data(dyngraph::testing::data_dir() / "interaction/recorded_trackfiles", c, quiet({}, msg)), 0.3, 1);
    Predictor predictor(c);
    auto o = few_steps(dir.path() / "interaction", 4);
    const auto r = train_progd(predictor, train, val, fc::DatasetFormat::interaction, o);
    CHECK(r.state.step == 4);
    REQUIRE(r.last_metrics.count("minJointFDE") == 1);
    CHECK(std::isfinite(r.last_metrics.at("minJointFDE")));
    CHECK(r.last_metrics.at("skipped_cases") == 0);
    const auto cv = constant_velocity_metrics(val, fc::DatasetFormat::interaction);
    CHECK(cv.at("minJointFDE") == doctest::Approx(0));  // the fixture's cars drive at constant velocity
    // The run folder's best checkpoint loads into a predictor of the same config.
    CHECK_NOTHROW(Predictor(c, dir.path() / "interaction/best.safetensors"));
  }
  {
    Config c = testing::tiny_config();
    c.observed_steps = 50;
    c.future_steps = 60;
    c.steps_per_snapshot = 20;
    const fs::path av2 = dyngraph::testing::data_dir() / "av2/forecasting_scenarios";
    TrainingDataOptions o = quiet({}, msg);
    o.format = fc::DatasetFormat::av2;
    const PreprocessedData data = load_training_data(av2, c, o);
    REQUIRE(data.scenes.size() == 1);
    Predictor predictor(c);
    const auto r = train_progd(predictor, data, data, fc::DatasetFormat::av2, few_steps(dir.path() / "av2", 2));
    CHECK(r.state.step == 2);
    CHECK(std::isfinite(r.last_metrics.at("minFDE")));
    CHECK(r.state.best_metric == "minFDE");
  }
}

TEST_CASE("progd training: validation metrics are the numbers progd metrics gives for the written submission") {
  // Cases without roles (train/val data): the ground truth decides who is evaluated, official variant (vehicles
  // observed at every future step). One car gets a gap in its future: it is not evaluated, so even a forecast
  // 1 km off leaves the metrics unchanged, while the same error on an evaluated car changes them.
  const Config c = testing::tiny_config();
  PreprocessedData val;
  val.ground_truth = testing::synthetic_cases(c, 6);
  for (fc::Scenario& s : val.ground_truth)
    for (fc::Agent& a : s.agents) a.roles = {};
  fc::Scenario& first = val.ground_truth[0];
  const Index present = first.split.present_step(), last = first.num_steps() - 1;
  std::vector<Index> throughout;
  for (Index a = 0; a < first.num_agents(); ++a) {
    const fc::Agent& agent = first.agents[static_cast<std::size_t>(a)];
    bool all = fc::is_vehicle(agent.type);
    for (Index t = present; t <= last; ++t) all = all && agent.is_valid(t);
    if (all) throughout.push_back(a);
  }
  REQUIRE(throughout.size() >= 2);
  const Index gapped = throughout[0], evaluated = throughout[1];
  first.agents[static_cast<std::size_t>(gapped)].valid[static_cast<std::size_t>(present + 2)] = 0;

  const fc::ConstantVelocityPredictor cv;
  std::vector<fc::Prediction> predictions;
  for (const fc::Scenario& s : val.ground_truth) predictions.push_back(cv.predict(s));
  const auto metrics = forecast_metrics(val, predictions, fc::DatasetFormat::interaction);
  CHECK(metrics.at("skipped_cases") == 0);

  // The oracle: the submission files written from the same forecasts, scored from disk.
  dyngraph::testing::ScratchDir dir("progd-val-metrics");
  fc::CasesByLocation by_location;
  std::map<std::string, std::vector<fc::Prediction>> predictions_by_location;
  for (std::size_t i = 0; i < predictions.size(); ++i) {
    by_location[val.ground_truth[i].location].push_back(val.ground_truth[i]);
    predictions_by_location[val.ground_truth[i].location].push_back(predictions[i]);
  }
  for (const auto& [location, cases] : by_location)
    fc::write_interaction_submission(dir.path() / fc::interaction_submission_file_name(location), cases,
                                     predictions_by_location.at(location));
  const fc::InteractionSummary from_files = fc::summarize_interaction(
      fc::evaluate_interaction_submissions(by_location, dir.path(), fc::InteractionVariant::Official),
      fc::InteractionVariant::Official);
  CHECK(metrics.at("minJointADE") == from_files.min_joint_ade);
  CHECK(metrics.at("minJointFDE") == from_files.min_joint_fde);
  CHECK(metrics.at("minJointMR") == from_files.min_joint_mr);

  auto moved_by_a_kilometre = [&](Index agent) {
    std::vector<fc::Prediction> p = predictions;
    const Index slot = p[0].slot_of(agent);
    REQUIRE(slot >= 0);
    p[0].trajectory(0, slot).col(0).array() += 1000.0;
    return forecast_metrics(val, p, fc::DatasetFormat::interaction).at("minJointFDE");
  };
  CHECK(moved_by_a_kilometre(gapped) == metrics.at("minJointFDE"));
  CHECK(moved_by_a_kilometre(evaluated) > metrics.at("minJointFDE") + 1.0);
}

TEST_CASE("progd training: NaN observed tracks stop the run at the gradient-norm check; last stays loadable") {
  // NaN inputs of case 1 leave the loss finite (padded-step masking) but make the gradient NaN; the guard names
  // it, the step is not applied, and the periodic checkpoint of an earlier step loads with finite weights.
  // (NaN ground truth marked valid is refused earlier by progd_loss itself.)
  dyngraph::testing::ScratchDir dir("progd-nan");
  const Config c = testing::tiny_config();
  const auto cases = testing::synthetic_cases(c, 8);
  PreprocessedData data;
  data.scenes = testing::scene_inputs(c, cases);
  data.ground_truth = cases;
  data.scenes[5].history.setConstant(std::numeric_limits<float>::quiet_NaN());
  Predictor predictor(c);
  auto o = few_steps(dir.path(), 10);
  o.checkpoint_every = 1;
  std::int64_t failed = 0;
  try {
    train_progd(predictor, data, {}, fc::DatasetFormat::interaction, o);
    FAIL("NaN tracks trained on");
  } catch (const dyngraph::train::NonFiniteLossError& e) {
    CHECK(e.term() == "gradient norm");
    CHECK(std::string(e.what()).find("training step " + std::to_string(e.step())) != std::string::npos);
    failed = e.step();
  }
  // Case 5 sits in batch (position of 5 in epoch 1's order) / 2 of 4.
  const auto order = dyngraph::train::epoch_order(o.seed, 0, 8);
  CHECK(failed == (std::find(order.begin(), order.end(), Index{5}) - order.begin()) / 2 + 1);
  if (failed > 1) {
    Predictor reloaded(c, dir.path() / "last.safetensors");
    for (const auto& p : reloaded.parameters()) CHECK(p.value.allFinite());
  }
}
