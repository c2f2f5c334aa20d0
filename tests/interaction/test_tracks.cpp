// Raw INTERACTION track files and the v1.2 challenge CSVs: the real fixture, hand-written cases, round trips.
#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include "dyngraph/forecast/interaction.hpp"
#include "test_support.hpp"

using namespace dyngraph::forecast;
using namespace dyngraph::forecast::interaction;
using dyngraph::Index;
using dyngraph::testing::data_dir;
using dyngraph::testing::ScratchDir;

namespace {
const std::filesystem::path kTrackFile =
    data_dir() / "interaction/recorded_trackfiles/.TestScenarioForScripts/vehicle_tracks_000.csv";

bool same_double(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

void check_equal(const Scenario& a, const Scenario& b) {
  CHECK(a.id == b.id);
  CHECK(a.location == b.location);
  CHECK(a.first_frame == b.first_frame);
  CHECK(a.first_timestamp_s == b.first_timestamp_s);
  REQUIRE(a.agents.size() == b.agents.size());
  for (std::size_t i = 0; i < a.agents.size(); ++i) {
    const Agent &p = a.agents[i], &q = b.agents[i];
    CHECK(p.id == q.id);
    CHECK(p.type == q.type);
    CHECK(p.roles.is_ego == q.roles.is_ego);
    CHECK(p.roles.to_predict == q.roles.to_predict);
    CHECK(p.valid == q.valid);
    for (std::size_t t = 0; t < p.states.size(); ++t) {
      if (!p.valid[t]) continue;
      const AgentState &s = p.states[t], &u = q.states[t];
      CHECK(s.x == u.x);
      CHECK(s.y == u.y);
      CHECK(s.vx == u.vx);
      CHECK(s.vy == u.vy);
      CHECK(same_double(s.yaw, u.yaw));
      CHECK(same_double(s.length, u.length));
      CHECK(same_double(s.width, u.width));
    }
  }
}
}  // namespace

TEST_CASE("the real vehicle_tracks_000.csv: two cars, 170 rows, the documented values") {
  const auto tracks = read_track_file(kTrackFile);
  REQUIRE(tracks.size() == 2);
  const RecordedTrack &a = tracks[0], &b = tracks[1];
  CHECK(a.id == "1");
  CHECK(b.id == "2");
  CHECK(a.type == AgentType::Car);
  CHECK(b.type == AgentType::Car);
  CHECK(a.states.size() + b.states.size() == 170);
  CHECK(a.first_frame == 1);
  CHECK(a.last_frame() == 100);
  CHECK(a.first_timestamp_ms == 100);
  CHECK(b.first_frame == 31);
  CHECK(b.last_frame() == 100);
  CHECK(b.first_timestamp_ms == 3100);
  for (std::size_t i = 0; i < a.states.size(); ++i) {
    const AgentState& s = a.states[i];
    CHECK(s.x == static_cast<double>(i + 1));
    CHECK(s.y == 2.5);
    CHECK(s.vx == 10.0);
    CHECK(s.vy == 0.0);
    CHECK(s.yaw == 0.0);
    CHECK(s.length == 4.0);
    CHECK(s.width == 1.8);
  }
  for (std::size_t i = 0; i < b.states.size(); ++i) {
    const AgentState& s = b.states[i];
    CHECK(s.x == static_cast<double>(100 - i));
    CHECK(s.y == 5.5);
    CHECK(s.vx == 10.0);  // the fixture's sign inconsistency, kept as written
    CHECK(s.yaw == 3.1415);
    CHECK(s.length == 4.0);
    CHECK(s.width == 1.8);
  }
}

TEST_CASE("cut_into_cases: 40-frame windows of the real recording") {
  const auto tracks = read_track_file(kTrackFile);
  const auto cases = cut_into_cases(tracks, {TimeSplit::interaction(), 40, "TestScenarioForScripts"});
  REQUIRE(cases.size() == 2);  // windows start at frames 1 and 41; 81..120 runs past frame 100
  const Scenario& c1 = cases[0];
  CHECK(c1.id == "1");
  CHECK(c1.location == "TestScenarioForScripts");
  CHECK(c1.first_frame == 1);
  CHECK(c1.first_timestamp_s == doctest::Approx(0.1));
  REQUIRE(c1.agents.size() == 2);
  CHECK(c1.agents[1].id == "2");
  for (Index t = 0; t < 40; ++t) {
    CHECK(c1.agents[0].is_valid(t));
    CHECK(c1.agents[0].at(t).x == static_cast<double>(t + 1));
    CHECK(c1.agents[1].is_valid(t) == (t >= 30));  // track 2 starts at frame 31
  }
  CHECK(c1.agents[1].at(30).x == 100.0);
  const Scenario& c2 = cases[1];
  CHECK(c2.first_frame == 41);
  CHECK(c2.first_timestamp_s == doctest::Approx(4.1));
  CHECK(c2.agents[0].at(0).x == 41.0);
  CHECK(c2.agents[1].at(0).x == 90.0);  // frame 41 of track 2: 100 - (41 - 31)
  // A stride of 20 frames gives windows at 1, 21, 41, 61.
  CHECK(cut_into_cases(tracks, {TimeSplit::interaction(), 20, ""}).size() == 4);
}

TEST_CASE("cut_into_cases jumps over gaps: tracks at frames 1 and 1e12 give two cases, not 2.5e10 windows") {
  auto track = [](std::string id, std::int64_t first, std::size_t frames) {
    RecordedTrack t;
    t.id = std::move(id);
    t.type = AgentType::Car;
    t.first_frame = first;
    t.first_timestamp_ms = 100 * first;
    t.states.assign(frames, AgentState{0, 0, 1, 0, 0, 4, 1.8});
    return t;
  };
  const std::int64_t far = 1'000'000'000'000;
  const std::vector<RecordedTrack> tracks = {track("1", 1, 40), track("2", far, 60), track("3", far + 200, 5)};
  const std::vector<Scenario> cases = cut_into_cases(tracks, {TimeSplit::interaction(), 40, "Gap"});
  // Windows start on the grid 1 + 40 k (present frame = start + 9). Track 2 is present from the window at
  // 1e12 + 1 (the first grid start >= 1e12 - 9) and at 1e12 + 41; the next window that could see track 3 starts
  // at 1e12 + 201 and runs past the recording's last frame 1e12 + 204.
  REQUIRE(cases.size() == 3);
  CHECK(cases[0].first_frame == 1);
  CHECK(cases[1].first_frame == far + 1);
  CHECK(cases[2].first_frame == far + 41);
  CHECK(cases[1].agents.size() == 1);
  CHECK(cases[1].first_timestamp_s == doctest::Approx(100.0 * static_cast<double>(far + 1) / 1000.0));
  CHECK(cases[2].id == "3");
}

TEST_CASE("pedestrian track files: 8 columns by name, string ids, NaN boxes") {
  const std::string text =
      "frame_id,track_id,agent_type,timestamp_ms,x,y,vx,vy\n"
      "5,P1,pedestrian/bicycle,500,1.5,2.25,0.5,-0.25\n"
      "6,P1,pedestrian/bicycle,600,2,2,0.5,-0.25\n"
      "1,P2,pedestrian/bicycle,100,-3,4,0,0\r\n";
  const auto tracks = parse_track_file(text, "pedestrian_tracks_000.csv");
  REQUIRE(tracks.size() == 2);
  CHECK(tracks[0].id == "P1");
  CHECK(tracks[0].type == AgentType::PedestrianOrBicycle);
  CHECK(tracks[0].first_frame == 5);
  REQUIRE(tracks[0].states.size() == 2);
  CHECK(tracks[0].states[0].y == 2.25);
  CHECK(tracks[0].states[0].vy == -0.25);
  CHECK(std::isnan(tracks[0].states[0].yaw));
  CHECK(std::isnan(tracks[0].states[1].length));
  CHECK(tracks[1].states[0].x == -3.0);
}

TEST_CASE("raw track files round-trip: the real file is written back byte for byte") {
  const auto path = data_dir() / "interaction/recorded_trackfiles/.TestScenarioForScripts/vehicle_tracks_000.csv";
  const std::string original = read_text_file(path);
  const auto tracks = parse_track_file(original, path.string());
  CHECK(format_track_file(tracks, TrackFileKind::Vehicle) == original);

  const std::string pedestrians =
      "track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy\n"
      "P1,5,500,pedestrian/bicycle,1.5,2.25,0.5,-0.25\n"
      "P1,6,600,pedestrian/bicycle,2,2,0.5,-0.25\n"
      "P2,1,100,pedestrian/bicycle,-3,4,0,0\n";
  const auto walkers = parse_track_file(pedestrians, "pedestrian_tracks_000.csv");
  CHECK(format_track_file(walkers, TrackFileKind::Pedestrian) == pedestrians);

  ScratchDir dir("track-writer");
  write_track_file(dir.path() / "vehicle_tracks_001.csv", tracks, TrackFileKind::Vehicle);
  const auto back = read_track_file(dir.path() / "vehicle_tracks_001.csv");
  REQUIRE(back.size() == 2);
  CHECK(back[1].first_frame == 31);
  CHECK(back[1].states.back().x == 31.0);
  // A car cannot go into a pedestrian file, nor a pedestrian without a box into a vehicle file.
  CHECK_THROWS_AS(format_track_file(tracks, TrackFileKind::Pedestrian), dyngraph::Error);
  CHECK_THROWS_AS(format_track_file(walkers, TrackFileKind::Vehicle), dyngraph::Error);
}

namespace {
// Two train cases; columns in a shuffled order; a pedestrian with empty box fields; case 2's rows interleave.
const std::string kTrain =
    "case_id,track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width\n"
    "1.0,1,1,100,car,1017.5,960.25,1.5,-0.5,0.3,4.5,1.9\n"
    "1.0,1,2,200,car,1017.65,960.2,1.5,-0.5,0.31,4.5,1.9\n"
    "1.0,P3,2,200,pedestrian/bicycle,1000,950,0.1,0.2,,,\n"
    "1.0,P3,40,4000,pedestrian/bicycle,1001,951,0.1,0.2,,,\n"
    "2.0,1,10,1000,car,5,6,7,8,-3.1,4,2\n"
    "2.0,2,10,1000,car,15,16,17,18,3.1,4.25,2.125\n";
const std::string kTest =
    "case_id,track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width,interesting_agent,"
    "track_to_predict\n"
    "7,4,9,900,car,1,2,3,4,0.5,4,1.8,1,1\n"
    "7,4,10,1000,car,1.5,2,3,4,0.5,4,1.8,1,1\n"
    "7,5,10,1000,car,8,9,0,0,0,4,1.8,0,1\n"
    "7,6,10,1000,pedestrian/bicycle,20,21,0,0,,,,0,0\n";
}  // namespace

TEST_CASE("challenge train/val CSV: one Scenario per case_id, steps from frame_id") {
  const ChallengeCsv csv = parse_challenge_csv(kTrain, "DR_X_train.csv", "DR_X");
  CHECK(csv.kind == ChallengeKind::TrainVal);
  REQUIRE(csv.cases.size() == 2);
  const Scenario& c = csv.cases[0];
  CHECK(c.id == "1.0");
  CHECK(c.location == "DR_X");
  CHECK(c.num_steps() == 40);
  CHECK(c.first_frame == 1);
  CHECK(c.first_timestamp_s == doctest::Approx(0.1));
  REQUIRE(c.agents.size() == 2);
  const Agent& car = c.agents[0];
  CHECK(car.id == "1");
  CHECK(car.is_valid(0));
  CHECK(car.is_valid(1));
  CHECK_FALSE(car.is_valid(2));
  CHECK(car.at(1).x == 1017.65);
  CHECK(car.at(1).yaw == 0.31);
  CHECK(car.at(0).width == 1.9);
  const Agent& ped = c.agents[1];
  CHECK(ped.id == "P3");
  CHECK(ped.type == AgentType::PedestrianOrBicycle);
  CHECK_FALSE(ped.is_valid(0));
  CHECK(ped.is_valid(1));
  CHECK(ped.is_valid(39));
  CHECK(std::isnan(ped.at(39).yaw));
  CHECK(ped.at(39).x == 1001.0);
  CHECK(csv.cases[1].agents.size() == 2);
  CHECK(csv.cases[1].agents[1].at(9).width == 2.125);
  CHECK(location_from_challenge_file_name("dir/DR_USA_Intersection_EP0_val.csv") == "DR_USA_Intersection_EP0");
  CHECK(location_from_challenge_file_name("DR_CHN_Merging_ZS0_obs_12.csv") == "DR_CHN_Merging_ZS0");
  CHECK(location_from_challenge_file_name("other.csv") == "other");
  CHECK(location_from_challenge_file_name("DR_X_train_7.csv") == "DR_X");
  CHECK(location_from_challenge_file_name("Name_2019.csv") == "Name_2019");
  CHECK(location_from_challenge_file_name("DR_X_val.txt") == "DR_X_val");
}

TEST_CASE("challenge test CSV: roles, and only the 10 observed steps valid") {
  const ChallengeCsv csv = parse_challenge_csv(kTest, "DR_X_obs.csv", "DR_X");
  CHECK(csv.kind == ChallengeKind::Test);
  REQUIRE(csv.cases.size() == 1);
  const Scenario& c = csv.cases[0];
  CHECK(c.num_steps() == 40);
  REQUIRE(c.agents.size() == 3);
  CHECK(c.agents[0].roles.is_ego);
  CHECK(c.agents[0].roles.to_predict);
  CHECK_FALSE(c.agents[1].roles.is_ego);
  CHECK(c.agents[1].roles.to_predict);
  CHECK_FALSE(c.agents[2].roles.to_predict);
  for (const Agent& a : c.agents)
    for (Index t = 10; t < 40; ++t) CHECK_FALSE(a.is_valid(t));
  CHECK(c.agents[0].is_valid(8));
  CHECK(c.agents[0].at(9).x == 1.5);
}

TEST_CASE("challenge CSV round trips: read -> write -> read equal, write -> read -> write byte-identical") {
  ScratchDir dir("interaction-roundtrip");
  for (const auto& [text, name] : {std::pair{kTrain, "DR_X_train.csv"}, std::pair{kTest, "DR_X_obs.csv"}}) {
    const ChallengeCsv first = parse_challenge_csv(text, name, "DR_X");
    const auto path = dir.path() / name;
    write_challenge_csv(path, first.cases, first.kind);
    const ChallengeCsv second = read_challenge_csv(path);
    CHECK(second.kind == first.kind);
    REQUIRE(second.cases.size() == first.cases.size());
    for (std::size_t i = 0; i < first.cases.size(); ++i) check_equal(first.cases[i], second.cases[i]);
    const std::string written = read_text_file(path);
    CHECK(format_challenge_csv(second.cases, second.kind) == written);
  }
  // The real recording, cut into cases, survives the challenge format.
  const auto cases = cut_into_cases(read_track_file(kTrackFile), {TimeSplit::interaction(), 40, "T"});
  const std::string text = format_challenge_csv(cases, ChallengeKind::TrainVal);
  const ChallengeCsv back = parse_challenge_csv(text, "T_train.csv", "T");
  REQUIRE(back.cases.size() == 2);
  CHECK(back.cases[1].first_frame == 1);  // challenge cases count frames from 1
  CHECK(back.cases[1].first_timestamp_s == doctest::Approx(4.1));
  CHECK(back.cases[1].agents[1].at(0).x == 90.0);
  CHECK(format_challenge_csv(back.cases, ChallengeKind::TrainVal) == text);
}

TEST_CASE("challenge CSV writer refuses what the format cannot hold") {
  ChallengeCsv csv = parse_challenge_csv(kTrain, "DR_X_train.csv", "DR_X");
  Scenario bad = csv.cases[0];
  bad.agents[0].type = AgentType::Vehicle;
  CHECK_THROWS_AS(format_challenge_csv(std::span(&bad, 1), ChallengeKind::TrainVal), dyngraph::Error);
  bad = csv.cases[0];
  bad.agents[0].states[0].yaw = std::nan("");
  CHECK_THROWS_AS(format_challenge_csv(std::span(&bad, 1), ChallengeKind::TrainVal), dyngraph::Error);
  bad = csv.cases[0];
  bad.split = TimeSplit::argoverse2();
  CHECK_THROWS_AS(format_challenge_csv(std::span(&bad, 1), ChallengeKind::TrainVal), dyngraph::Error);
}
