// Mutated inputs: every reader either succeeds or throws a dyngraph::Error; nothing crashes or reads out of
// bounds (run under the sanitizers in CI builds that enable them).
#include <doctest/doctest.h>

#include <random>
#include <string>

#include "dyngraph/forecast/interaction.hpp"
#include "dyngraph/forecast/lane_graph.hpp"
#include "test_support.hpp"

using namespace dyngraph::forecast;
using namespace dyngraph::forecast::interaction;

namespace {
std::string mutate(const std::string& in, std::mt19937& rng) {
  std::string s = in;
  const char alphabet[] = ",\"\n\r.-+0123456789eEnaN <>/=";
  const int edits = 1 + static_cast<int>(rng() % 4);
  for (int k = 0; k < edits && !s.empty(); ++k) {
    const std::size_t at = rng() % s.size();
    switch (rng() % 4) {
      case 0: s[at] = alphabet[rng() % (sizeof alphabet - 1)]; break;
      case 1: s.erase(at, 1 + rng() % 8); break;
      case 2: s.insert(at, 1, alphabet[rng() % (sizeof alphabet - 1)]); break;
      default: s.resize(at); break;
    }
  }
  return s;
}

template <class F>
int run(const std::string& seed, int rounds, F&& read) {
  std::mt19937 rng(12345);
  int rejected = 0;
  for (int i = 0; i < rounds; ++i) {
    const std::string input = mutate(seed, rng);
    try {
      read(input);
    } catch (const dyngraph::Error&) {
      ++rejected;
    }
  }
  return rejected;
}
}  // namespace

TEST_CASE("mutated challenge and track CSVs") {
  const std::string train =
      "case_id,track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width\n"
      "1,1,1,100,car,1017.5,960.25,1.5,-0.5,0.3,4.5,1.9\n"
      "1,1,2,200,car,1017.65,960.2,1.5,-0.5,0.31,4.5,1.9\n"
      "1,P3,2,200,pedestrian/bicycle,1000,950,0.1,0.2,,,\n"
      "2,\"1\",10,1000,car,5,6,7,8,-3.1,4,2\n";
  const int rejected = run(train, 3000, [](const std::string& s) {
    const ChallengeCsv csv = parse_challenge_csv(s, "f_train.csv", "f");
    format_challenge_csv(csv.cases, csv.kind);
  });
  CHECK(rejected > 0);
  CHECK(rejected < 3000);
  const std::string tracks = read_text_file(dyngraph::testing::data_dir() /
                                            "interaction/recorded_trackfiles/.TestScenarioForScripts/vehicle_tracks_000.csv");
  run(tracks.substr(0, 800), 3000, [](const std::string& s) { cut_into_cases(parse_track_file(s, "t.csv")); });
}

TEST_CASE("mutated lanelet2 maps") {
  const std::string osm = read_text_file(dyngraph::testing::data_dir() / "interaction/maps/.TestScenarioForScripts.osm");
  const int rejected = run(osm, 3000, [](const std::string& s) {
    const LaneMap m = parse_lanelet2_osm(s, "m.osm", "m");
    const LaneGraph g = build_lane_graph(m);
    format_lanelet2_osm(m);
  });
  CHECK(rejected > 0);
}
