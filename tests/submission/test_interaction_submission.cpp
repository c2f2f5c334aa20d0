// INTERACTION submission CSV: writer -> reader round trip, reading by header name (extra columns, any order,
// FJMP-style float ids), strict errors with file/line/field, matching to ground truth and role transfer.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "dyngraph/forecast/baselines.hpp"
#include "dyngraph/forecast/submission.hpp"
#include "metrics/scenario_builders.hpp"
#include "test_support.hpp"

using namespace dyngraph;
using namespace dyngraph::forecast;
using dyngraph::testing::make_scenario;
using dyngraph::testing::straight_agent;

namespace {

Scenario test_case(const std::string& id) {
  const TimeSplit split = TimeSplit::interaction();
  Scenario s = make_scenario(id, {straight_agent("1", 0, 0, 8, 1, split), straight_agent("2", 20, 5, -6, 0, split),
                                  straight_agent("3", -30, -4, 0, 7, split)});
  s.first_timestamp_s = 0.1;  // frame 1 at 100 ms, as in the challenge files
  for (Agent& a : s.agents) a.roles.to_predict = true;
  s.agents[0].roles.is_ego = true;
  s.agents[2].roles.to_predict = false;
  return s;
}

// Header plus `rows` for a one-mode file; each row: case,track,frame,ts,predict,ego,x,y,psi.
std::string one_mode_file(const std::string& rows) {
  return "case_id,track_id,frame_id,timestamp_ms,track_to_predict,interesting_agent,x1,y1,psi_rad1\n" + rows;
}

std::string full_track(const std::string& case_id, const std::string& track, int first = 11, int count = 30,
                       const std::string& flags = "1,0") {
  std::string out;
  for (int f = first; f < first + count; ++f)
    out += case_id + "," + track + "," + std::to_string(f) + "," + std::to_string(100 * f) + "," + flags + ",1.5," +
           std::to_string(f) + ",0.25\n";
  return out;
}

}  // namespace

TEST_CASE("submission round trip: write, read, back to a prediction") {
  std::vector<Scenario> cases = {test_case("4"), test_case("5")};
  std::vector<Prediction> preds;
  KinematicOptions o;
  o.hypotheses.resize(3);
  for (const Scenario& s : cases) preds.push_back(KinematicPredictor(o).predict(s));
  // Agent 3 has no to_predict role: the predictor leaves it out.
  CHECK(preds[0].agents == std::vector<Index>{0, 1});
  const std::string text = format_interaction_submission(cases, preds);
  CHECK(text.substr(0, text.find('\n')) ==
        "case_id,track_id,frame_id,timestamp_ms,track_to_predict,interesting_agent,x1,y1,psi_rad1,x2,y2,psi_rad2,x3,y3,"
        "psi_rad3");
  CHECK(text.find("\n4,1,11,1100,1,1,") != std::string::npos);  // the ego row
  CHECK(text.find("\n5,2,40,4000,1,0,") != std::string::npos);

  dyngraph::testing::ScratchDir dir("submission");
  const auto path = dir.path() / interaction_submission_file_name("Test_Location");
  write_interaction_submission(path, cases, preds);
  const std::vector<SubmissionCase> back = read_interaction_submission(path);
  REQUIRE(back.size() == 2);
  CHECK(back[1].case_id == "5");
  CHECK(back[0].num_modes == 3);
  CHECK(back[0].num_steps == 30);
  CHECK(back[0].first_frame == 11);
  CHECK(back[0].tracks.size() == 2);
  CHECK(back[0].tracks[0].interesting_agent);
  CHECK_FALSE(back[0].tracks[1].interesting_agent);
  CHECK(back[0].first_line == 2);
  CHECK(back[1].first_line == 2 + 60);
  for (std::size_t c = 0; c < 2; ++c) {
    const Prediction p = to_prediction(back[c], cases[c]);
    CHECK(p.agents == preds[c].agents);
    CHECK(p.positions == preds[c].positions);  // shortest round-trip decimals: bit exact
    CHECK(p.yaw == preds[c].yaw);
    CHECK(p.probabilities[0] == doctest::Approx(1.0 / 3.0));
  }
}

TEST_CASE("the writer derives yaw from positions when the prediction has none, and marks all tracks on val data") {
  Scenario s = test_case("9");
  for (Agent& a : s.agents) a.roles = {};
  Prediction p = ConstantVelocityPredictor{}.predict(s);
  p.yaw.resize(0);
  const std::vector<Scenario> cases = {s};
  const std::vector<Prediction> preds = {p};
  const auto back = parse_interaction_submission(format_interaction_submission(cases, preds), "mem.csv");
  REQUIRE(back[0].tracks.size() == 3);  // all vehicles seen at the present
  for (const SubmissionTrack& t : back[0].tracks) CHECK(t.track_to_predict);
  CHECK(back[0].tracks[1].yaw[0] == doctest::Approx(M_PI));       // agent 2 drives along -x
  CHECK(back[0].tracks[2].yaw[29] == doctest::Approx(M_PI / 2));  // agent 3 along +y
}

TEST_CASE("the reader maps columns by name and accepts FJMP-style float ids and flags") {
  std::string text = "track_id,case_id,frame_id,timestamp_ms,agent_type,track_to_predict,interesting_agent,psi_rad1,y1,x1\n";
  for (int f = 11; f <= 40; ++f)
    text += "2," + std::string("3.0,") + std::to_string(f) + "," + std::to_string(100 * f) + ",car,1.0,0.0,0.5," +
            std::to_string(f) + ",7\n";
  const auto cases = parse_interaction_submission(text, "fjmp_sub.csv");
  REQUIRE(cases.size() == 1);
  CHECK(cases[0].case_id == "3.0");
  CHECK(cases[0].num_modes == 1);
  CHECK(cases[0].tracks[0].positions(29, 0) == 7.0);
  CHECK(cases[0].tracks[0].positions(29, 1) == 40.0);
  const Scenario gt = test_case("3");
  const Prediction p = to_prediction(cases[0], gt);
  CHECK(p.agents == std::vector<Index>{1});
  CHECK(canonical_id("12.000") == "12");
  CHECK(canonical_id("P12") == "P12");
  CHECK(canonical_id("1.5") == "1.5");
}

TEST_CASE("strict reader errors name file, line and field") {
  CHECK_THROWS_WITH_AS(parse_interaction_submission("case_id,track_id,frame_id,timestamp_ms,track_to_predict,x1,y1,psi_rad1\n", "a.csv"),
                       doctest::Contains("a.csv:1: interesting_agent: missing column"), InputError);
  CHECK_THROWS_WITH_AS(
      parse_interaction_submission("case_id,track_id,frame_id,timestamp_ms,track_to_predict,interesting_agent,x1,y1\n", "a.csv"),
      "a.csv:1: psi_rad1: missing column; the header has: case_id,track_id,frame_id,timestamp_ms,track_to_predict,"
      "interesting_agent,x1,y1",
      InputError);
  CHECK_THROWS_WITH_AS(parse_interaction_submission("case_id,track_id,frame_id,timestamp_ms,track_to_predict,"
                                                    "interesting_agent,x1,y1,psi_rad1,x3,y3,psi_rad3\n",
                                                    "a.csv"),
                       doctest::Contains("a.csv:1: x2: missing column, but mode 3 is present"), InputError);
  std::string rows = full_track("1", "1");
  rows.replace(rows.find("1.5"), 3, "1.5x");
  CHECK_THROWS_WITH_AS(parse_interaction_submission(one_mode_file(rows), "b.csv"), "b.csv:2: x1: '1.5x' is not a number",
                       InputError);
  rows = full_track("1", "1") + full_track("1", "1", 40, 1);
  CHECK_THROWS_WITH_AS(parse_interaction_submission(one_mode_file(rows), "c.csv"),
                       "c.csv:32: frame_id: duplicate (case_id, track_id, frame_id) = (1, 1, 40)", InputError);
  rows = full_track("1", "1") + full_track("1", "2", 11, 29);
  CHECK_THROWS_WITH_AS(parse_interaction_submission(one_mode_file(rows), "d.csv"),
                       doctest::Contains("d.csv:2: frame_id: track '2' of case 1 has frames 11..39 (29 rows)"), InputError);
  rows = full_track("1", "1", 11, 10) + full_track("1", "1", 22, 20);  // frame 21 missing
  CHECK_THROWS_WITH_AS(parse_interaction_submission(one_mode_file(rows), "e.csv"),
                       doctest::Contains("track '1' of case 1 has frames 11..41 (30 rows)"), InputError);
  rows = full_track("1", "1");
  rows.replace(rows.find(",1,0,"), 5, ",2,0,");
  CHECK_THROWS_WITH_AS(parse_interaction_submission(one_mode_file(rows), "f.csv"),
                       "f.csv:2: track_to_predict: '2', expected 0 or 1", InputError);
  rows = full_track("1", "1");
  const auto second = rows.find('\n') + 1;
  rows.replace(rows.find(",1,0,", second), 5, ",1,1,");
  CHECK_THROWS_WITH_AS(parse_interaction_submission(one_mode_file(rows), "g.csv"),
                       "g.csv:3: interesting_agent: changes within track '1' of case 1", InputError);
  rows = full_track("1", "1");
  rows.replace(rows.find(",1200,"), 6, ",1250,");
  CHECK_THROWS_WITH_AS(parse_interaction_submission(one_mode_file(rows), "h.csv"),
                       doctest::Contains("h.csv:3: timestamp_ms: expected 1200 for frame 12"), InputError);
  rows = full_track("1", "1");
  rows.replace(rows.find(",0.25"), 5, ",nan");
  CHECK_THROWS_AS(parse_interaction_submission(one_mode_file(rows), "i.csv"), InputError);
  CHECK_THROWS_AS(parse_interaction_submission(one_mode_file(full_track("1", "1") + "1,1\n"), "j.csv"), InputError);
}

TEST_CASE("matching a submission case to the ground truth") {
  const Scenario gt = test_case("1");
  auto cases = parse_interaction_submission(one_mode_file(full_track("1", "1") + full_track("1", "7")), "k.csv");
  CHECK_THROWS_WITH_AS(to_prediction(cases[0], gt), "k.csv:2: track_id: case 1: track '7' is not an agent of the ground truth",
                       InputError);
  cases = parse_interaction_submission(one_mode_file(full_track("1", "1", 10, 30)), "l.csv");
  CHECK_THROWS_WITH_AS(to_prediction(cases[0], gt), doctest::Contains("predictions start at frame 10, expected 11"),
                       InputError);
  cases = parse_interaction_submission(one_mode_file(full_track("2", "1")), "m.csv");
  CHECK_THROWS_WITH_AS(to_prediction(cases[0], gt), doctest::Contains("matched with ground-truth case 1"), InputError);
}

namespace {

// Ground truth without roles (train/val data): cars 1 and 2 are fully observed, car 3 lacks step 25.
Scenario val_case(const std::string& id) {
  Scenario gt = test_case(id);
  for (Agent& a : gt.agents) a.roles = {};
  gt.agents[2].valid[25] = 0;
  return gt;
}

std::vector<InteractionCaseMetrics> score(const CasesByLocation& gt, const std::filesystem::path& pred) {
  return evaluate_interaction_submissions(gt, pred, InteractionVariant::Official);
}

}  // namespace

TEST_CASE("the ground truth decides who is evaluated: a submission cannot drop a hard agent") {
  dyngraph::testing::ScratchDir dir("sub-targets");
  const CasesByLocation gt = {{"Loc", {val_case("1")}}};
  // Car 2 is left out and car 1 marked the interesting agent: the submission would decide the targets.
  { std::ofstream(dir.path() / "Loc_sub.csv") << one_mode_file(full_track("1", "1", 11, 30, "1,1")); }
  const std::string missing_agent = (dir.path() / "Loc_sub.csv").string() +
                                    ":2: track_id: case 1: no prediction for agent '2', which the ground truth evaluates";
  CHECK_THROWS_WITH_AS(score(gt, dir.path()), missing_agent.c_str(), InputError);
  // Both fully observed cars predicted (flags say nothing about targets): both evaluated, car 3 is not.
  { std::ofstream(dir.path() / "Loc_sub.csv") << one_mode_file(full_track("1", "1", 11, 30, "0,1") + full_track("1", "2", 11, 30, "0,0")); }
  const std::vector<InteractionCaseMetrics> m = score(gt, dir.path());
  REQUIRE(m.size() == 1);
  CHECK(m[0].num_agents == 2);
  CHECK_FALSE(m[0].ego_collision.has_value());  // no ego in val data, whatever the submission says
}

TEST_CASE("every ground-truth scenario needs its submission file, and every file a scenario") {
  dyngraph::testing::ScratchDir dir("sub-files");
  const CasesByLocation gt = {{"A", {val_case("1")}}, {"B", {val_case("1")}}};
  const std::string rows = one_mode_file(full_track("1", "1") + full_track("1", "2"));
  { std::ofstream(dir.path() / "A_sub.csv") << rows; }
  const std::string missing_file =
      (dir.path() / "B_sub.csv").string() + ": file name: no submission for ground-truth scenario 'B' (1 cases)";
  CHECK_THROWS_WITH_AS(score(gt, dir.path()), missing_file.c_str(), InputError);
  { std::ofstream(dir.path() / "B_sub.csv") << rows; }
  CHECK(score(gt, dir.path()).size() == 2);
  // An extra file is not mapped onto some scenario (it would count a scenario twice).
  { std::ofstream(dir.path() / "anything_sub.csv") << rows; }
  CHECK_THROWS_WITH_AS(score(gt, dir.path()),
                       doctest::Contains("anything_sub.csv: file name: matches no ground-truth scenario"), InputError);
  CHECK_THROWS_WITH_AS(score({{"A", {val_case("1")}}}, dir.path() / "anything_sub.csv"),
                       doctest::Contains("anything_sub.csv: file name: matches no ground-truth scenario"), InputError);
  CHECK(score({{"A", {val_case("1")}}}, dir.path() / "A_sub.csv").size() == 1);
}

TEST_CASE("predict never writes what metrics refuses: a case with no agent present at t = 0") {
  Scenario empty_present = val_case("2");
  for (Agent& a : empty_present.agents)
    for (Index s = 5; s < empty_present.num_steps(); ++s) a.valid[static_cast<std::size_t>(s)] = 0;
  const std::vector<Scenario> cases = {val_case("1"), empty_present};
  std::vector<Prediction> preds;
  for (const Scenario& s : cases) preds.push_back(ConstantVelocityPredictor{}.predict(s));
  CHECK(preds[1].num_agents() == 0);  // nobody to predict: the file gets no rows for case 2
  dyngraph::testing::ScratchDir dir("sub-empty");
  write_interaction_submission(dir.path() / "Loc_sub.csv", cases, preds);
  for (InteractionVariant v : {InteractionVariant::Official, InteractionVariant::Fjmp}) {
    const std::vector<InteractionCaseMetrics> m = evaluate_interaction_submissions({{"Loc", cases}}, dir.path(), v);
    REQUIRE(m.size() == 2);
    CHECK(m[0].num_agents == (v == InteractionVariant::Official ? 2 : 3));  // fjmp: car 3 is seen at the present and the end
    CHECK(m[1].num_agents == 0);
    const InteractionSummary sum = summarize_interaction(m, v);
    CHECK(sum.num_cases == 1);
    CHECK(sum.num_cases_not_scored == 1);
  }
}

TEST_CASE("two spellings of one id are an error, not two cases or a silent overwrite") {
  const std::string rows = full_track("1", "1") + full_track("1.0", "2");
  CHECK_THROWS_WITH_AS(parse_interaction_submission(one_mode_file(rows), "s.csv"),
                       "s.csv:32: case_id: '1.0' and '1' name the same case", InputError);
  CHECK_THROWS_WITH_AS(parse_interaction_submission(one_mode_file(full_track("1", "2") + full_track("1", "2.0")), "t.csv"),
                       "t.csv:32: track_id: '2.0' and '2' name the same track of case 1", InputError);
  // The same spelling again is just more rows of the case.
  CHECK(parse_interaction_submission(one_mode_file(full_track("1.0", "2") + full_track("1.0", "3")), "u.csv").size() == 1);
  dyngraph::testing::ScratchDir dir("sub-gt-ids");
  { std::ofstream(dir.path() / "Loc_sub.csv") << one_mode_file(full_track("1", "1") + full_track("1", "2")); }
  CHECK_THROWS_WITH_AS(score({{"Loc", {val_case("1"), val_case("1.0")}}}, dir.path()),
                       "ground truth of Loc: case ids '1' and '1.0' name the same case", Error);
}

TEST_CASE("frame and timestamp bounds keep the clock arithmetic free of overflow; states obey the shared rule") {
  auto one_row = [](const std::string& frame, const std::string& ts, const std::string& x = "1.5") {
    return one_mode_file("1,1," + frame + "," + ts + ",1,0," + x + ",2,0.25\n");
  };
  CHECK_THROWS_WITH_AS(parse_interaction_submission(one_row("9223372036854775807", "1100"), "v.csv"),
                       "v.csv:2: frame_id: 9223372036854775807 outside 0..1000000000000", InputError);
  CHECK_THROWS_WITH_AS(parse_interaction_submission(one_row("11", "-9223372036854775808"), "v.csv"),
                       "v.csv:2: timestamp_ms: -9223372036854775808 outside +-100000000000000", InputError);
  CHECK_THROWS_WITH_AS(parse_interaction_submission(one_row("11", "9223372036854775807"), "v.csv"),
                       doctest::Contains("v.csv:2: timestamp_ms: 9223372036854775807 outside"), InputError);
  CHECK_THROWS_WITH_AS(parse_interaction_submission(one_row("11", "1100", "1e308"), "w.csv"),
                       "w.csv:2: x1: 1e+308 is outside -1e7..1e7 m", InputError);
  CHECK(parse_interaction_submission(one_row("1000000000000", "100000000000000"), "x.csv").size() == 1);
}
