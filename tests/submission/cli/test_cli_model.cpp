// progd eval / predict / plot with a training run folder (progd/run_dir.hpp). The run folders here hold freshly
// initialised models (config.json + checkpoints written with io::save_checkpoint), which is all these commands
// read; what they compute is checked against the metrics command on the written submissions and against
// `predict --model progd --config --weights` on the same files.
#include <doctest/doctest.h>

#include <pugixml.hpp>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "dyngraph/io/checkpoint.hpp"
#include "progd/config.hpp"
#include "progd/predictor.hpp"
#include "progd/progd_fixtures.hpp"
#include "progd_runner.hpp"
#include "test_support.hpp"

namespace {

using progd_test::quoted;
using progd_test::read_json;
using progd_test::Run;
namespace fs = std::filesystem;

/// The suites' tiny model (d = 8) with a data set's horizon, 6 modes and 10 steps per snapshot.
progd::Config tiny(progd::Index observed_steps, progd::Index future_steps) {
  progd::Config c = progd::testing::tiny_config();
  c.preset = "small";  // config.json names a preset the reader knows; every size is overridden
  c.modes = 6;
  c.observed_steps = observed_steps;
  c.future_steps = future_steps;
  c.steps_per_snapshot = 10;
  return c;
}

/// A run folder as `progd train` leaves it: config.json, last.safetensors (seed 1) and best.safetensors (seed 2).
void write_run_dir(const fs::path& dir, progd::Config config) {
  fs::create_directories(dir);
  std::ofstream(dir / "config.json") << progd::to_json(config).dump(2) << "\n";
  for (const auto& [file, seed] : {std::pair{"last.safetensors", 1u}, std::pair{"best.safetensors", 2u}}) {
    config.seed = seed;
    progd::Predictor model(config);
    dyngraph::io::save_checkpoint<float>(dir / file, model.parameters(), nullptr, {progd::to_json(config), 0, 0});
  }
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The first case id of a challenge CSV and the distinct track ids the submission `sub` predicts for it.
std::pair<std::string, std::set<std::string>> first_case(const fs::path& csv, const fs::path& sub) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  std::getline(in, line);
  const std::string id = line.substr(0, line.find(','));
  std::set<std::string> tracks;
  std::ifstream s(sub);
  std::getline(s, line);
  while (std::getline(s, line)) {
    const auto c1 = line.find(','), c2 = line.find(',', c1 + 1);
    if (line.substr(0, c1) == id) tracks.insert(line.substr(c1 + 1, c2 - c1 - 1));
  }
  return {id, tracks};
}

}  // namespace

TEST_CASE("progd eval, predict and plot with a run folder on a generated INTERACTION set") {
  dyngraph::testing::ScratchDir dir("progd-run-interaction");
  const fs::path data = dir.path() / "data", val = data / "val", run = dir.path() / "run";
  Run r = progd_test::progd("generate --out " + quoted(data) + " --cases 16 --seed 4 --kinds intersection,merge --split-val 0.5",
                dir.path() / "log");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  write_run_dir(run, tiny(10, 30));

  r = progd_test::progd("eval --data " + quoted(val) + " --model " + quoted(run) + " --threads 2 --json " +
                quoted(dir.path() / "eval.json"),
            dir.path() / "log");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  CHECK(r.output.find("INTERACTION multi-agent (official): 8 cases") != std::string::npos);
  CHECK(r.output.find("       progd          cv   kinematic") != std::string::npos);
  CHECK(r.output.find("  minJointFDE  ") != std::string::npos);
  const nlohmann::json eval = read_json(dir.path() / "eval.json");

  // Each column equals `progd metrics` on the submission `progd predict` writes with that model.
  for (const std::string model : {"progd", "cv", "kinematic"}) {
    CAPTURE(model);
    const fs::path pred = dir.path() / ("pred-" + model);
    r = progd_test::progd("predict --model " + (model == "progd" ? quoted(run) : model) + " --data " + quoted(val) + " --out " +
                  quoted(pred),
              dir.path() / "log");
    REQUIRE_MESSAGE(r.status == 0, r.output);
    r = progd_test::progd("metrics --format interaction --gt " + quoted(val) + " --pred " + quoted(pred) + " --json " +
                  quoted(pred / "metrics.json"),
              dir.path() / "log");
    REQUIRE_MESSAGE(r.status == 0, r.output);
    CHECK(eval["models"][model] == read_json(pred / "metrics.json"));
  }
  CHECK(eval["models"]["progd"]["summary"]["num_cases"] == 8);

  // The run's model is its best checkpoint: the same files as --model progd with the run's config and best
  // weights, on one thread or two.
  r = progd_test::progd("predict --model progd --config " + quoted(run / "config.json") + " --weights " +
                quoted(run / "best.safetensors") + " --threads 1 --data " + quoted(val) + " --out " +
                quoted(dir.path() / "pred-weights"),
            dir.path() / "log");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  for (const std::string file : {"SYN_Intersection_sub.csv", "SYN_Merging_sub.csv"}) {
    CAPTURE(file);
    const std::string a = slurp(dir.path() / "pred-progd" / file), b = slurp(dir.path() / "pred-weights" / file);
    CHECK(!a.empty());
    CHECK(a == b);
  }

  // plot --model: the modes of the case over the map, and mode 2's decoder snapshots G1, G'1, ..., G'3.
  const auto [id, tracks] = first_case(val / "SYN_Intersection_val.csv", dir.path() / "pred-progd" / "SYN_Intersection_sub.csv");
  REQUIRE(!tracks.empty());
  r = progd_test::progd("plot --data " + quoted(val / "SYN_Intersection_val.csv") + " --case " + id + " --model " + quoted(run) +
                " --modes 3 --out " + quoted(dir.path() / "f.svg") + " --graph-out " + quoted(dir.path() / "g.svg") +
                " --graph-mode 2",
            dir.path() / "log");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  pugi::xml_document fig, graph;
  REQUIRE(fig.load_file((dir.path() / "f.svg").c_str()));
  CHECK(fig.select_nodes("//path[contains(@class, 'prediction')]").size() == 3 * tracks.size());
  CHECK(fig.select_nodes("//*[contains(@class, 'lane-centerline')]").size() > 0);
  REQUIRE(graph.load_file((dir.path() / "g.svg").c_str()));
  CHECK(graph.select_nodes("//circle[@class='agent-node']").size() == 6 * tracks.size());
  std::set<std::string> titles;
  for (const pugi::xpath_node& t : graph.select_nodes("//text")) titles.insert(t.node().child_value());
  for (const std::string name : {"G1", "G'1", "G2", "G'2", "G3", "G'3"})
    CHECK_MESSAGE(titles.count(name + "  (mode 2)") == 1, name);
}

TEST_CASE("progd eval and predict with a run folder on the real Argoverse 2 scenario") {
  const fs::path av2 = dyngraph::testing::data_dir() / "av2" / "forecasting_scenarios";
  dyngraph::testing::ScratchDir dir("progd-run-av2");
  const fs::path run = dir.path() / "run";
  write_run_dir(run, tiny(50, 60));
  Run r = progd_test::progd("eval --format av2 --data " + quoted(av2) + " --model " + quoted(run) + " --json " +
                    quoted(dir.path() / "eval.json"),
                dir.path() / "log");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  CHECK(r.output.find("Argoverse 2 multi-world: 1 scenarios, 2 scored actors") != std::string::npos);
  r = progd_test::progd("predict --format av2 --model " + quoted(run) + " --data " + quoted(av2) + " --out " + quoted(dir.path() / "p"),
            dir.path() / "log");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  r = progd_test::progd("metrics --format av2 --gt " + quoted(av2) + " --pred " + quoted(dir.path() / "p" / "av2_predictions.json") +
                " --strict-probabilities --json " + quoted(dir.path() / "m.json"),
            dir.path() / "log");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  CHECK(read_json(dir.path() / "eval.json")["models"]["progd"] == read_json(dir.path() / "m.json"));
  // The model's world probabilities are written: K of them, most likely first, summing to 1.
  const nlohmann::json pred = read_json(dir.path() / "p" / "av2_predictions.json");
  const nlohmann::json& p = pred["scenarios"][0]["probabilities"];
  REQUIRE(p.size() == 6);
  double sum = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    sum += p[k].get<double>();
    if (k > 0) CHECK(p[k].get<double>() <= p[k - 1].get<double>());
  }
  CHECK(sum == doctest::Approx(1.0).epsilon(1e-12));
  CHECK(p[0].get<double>() > p[5].get<double>());  // the model's own, not uniform
}
