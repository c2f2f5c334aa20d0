// AV2 predictions JSON: round trip and strict errors.
#include <doctest/doctest.h>

#include "dyngraph/forecast/baselines.hpp"
#include "dyngraph/forecast/submission.hpp"
#include "metrics/scenario_builders.hpp"
#include "test_support.hpp"

using namespace dyngraph;
using namespace dyngraph::forecast;
using dyngraph::testing::make_scenario;
using dyngraph::testing::straight_agent;

namespace {
Scenario av2_case() {
  const TimeSplit split = TimeSplit::argoverse2();
  Scenario s = make_scenario("0a1e", {straight_agent("AV", 0, 0, 5, 0, split, 4, 2, AgentType::Vehicle),
                                      straight_agent("138951", 0, 8, 3, 1, split, 4, 2, AgentType::Vehicle)},
                             split);
  s.agents[1].roles.category = TrackCategory::Focal;
  return s;
}
}  // namespace

TEST_CASE("AV2 predictions JSON round trip") {
  const std::vector<Scenario> cases = {av2_case()};
  const std::vector<Prediction> preds = {KinematicPredictor{}.predict(cases[0])};
  CHECK(preds[0].agents == std::vector<Index>{1});
  dyngraph::testing::ScratchDir dir("av2pred");
  write_av2_predictions(dir.path() / "pred.json", cases, preds);
  const auto back = read_av2_predictions(dir.path() / "pred.json");
  REQUIRE(back.size() == 1);
  CHECK(back[0].num_modes == 6);
  CHECK(back[0].num_steps == 60);
  CHECK(back[0].track_ids == std::vector<std::string>{"138951"});
  const Prediction p = to_prediction(back[0], cases[0], "pred.json");
  CHECK(p.positions == preds[0].positions);
  CHECK(p.probabilities == preds[0].probabilities);
}

TEST_CASE("AV2 predictions JSON errors name the file and the field") {
  CHECK_THROWS_WITH_AS(parse_av2_predictions("{\"format\": ", "p.json"), doctest::Contains("p.json@byte"), InputError);
  CHECK_THROWS_WITH_AS(parse_av2_predictions(R"({"format":"x","version":1,"scenarios":[]})", "p.json"),
                       "p.json: /format: expected \"dyngraph-av2-predictions\"", InputError);
  const std::string head = R"({"format":"dyngraph-av2-predictions","version":1,"scenarios":[{"scenario_id":"s",)";
  CHECK_THROWS_WITH_AS(parse_av2_predictions(head + R"("probabilities":[1],"tracks":[{"track_id":"a","x":[[1,2]],"y":[[1,"q"]]}]}]})", "p.json"),
                       "p.json: /scenarios/0/tracks/0/y/0/1: expected a number, found string", InputError);
  CHECK_THROWS_WITH_AS(parse_av2_predictions(head + R"("probabilities":[0.5,0.5],"tracks":[{"track_id":"a","x":[[1,2]],"y":[[1,2]]}]}]})", "p.json"),
                       "p.json: /scenarios/0/tracks/0: expected 2 trajectories in x and y (one per probability)", InputError);
  CHECK_THROWS_WITH_AS(parse_av2_predictions(head + R"("probabilities":[1],"tracks":[{"track_id":"a","x":[[1,2]],"y":[[1]]}]}]})", "p.json"),
                       doctest::Contains("/scenarios/0/tracks/0/x/0: expected 2 steps"), InputError);
  CHECK_THROWS_WITH_AS(parse_av2_predictions(head + R"("tracks":[]}]})", "p.json"),
                       "p.json: /scenarios/0/probabilities: missing", InputError);
  // The state rule every reader shares, JSON number overflow, and a key twice (the last would win).
  CHECK_THROWS_WITH_AS(parse_av2_predictions(head + R"("probabilities":[1],"tracks":[{"track_id":"a","x":[[1,2e300]],"y":[[1,2]]}]}]})", "p.json"),
                       doctest::Contains("e+300 is outside -1e7..1e7 m"), InputError);
  CHECK_THROWS_WITH_AS(parse_av2_predictions(head + R"("probabilities":[1e309],"tracks":[]}]})", "p.json"),
                       doctest::Contains("p.json: json: invalid JSON: "), InputError);
  CHECK_THROWS_WITH_AS(parse_av2_predictions(head + R"("probabilities":[1],"probabilities":[0.5],"tracks":[]}]})", "p.json"),
                       "p.json: json: invalid JSON: key 'probabilities' appears twice in one object", InputError);
  const auto ok = parse_av2_predictions(head + R"("probabilities":[1],"tracks":[{"track_id":"zz","x":[[1,2]],"y":[[1,2]]}]}]})", "p.json");
  CHECK_THROWS_WITH_AS(to_prediction(ok[0], av2_case(), "p.json"), doctest::Contains("matched with 0a1e"), InputError);
}
