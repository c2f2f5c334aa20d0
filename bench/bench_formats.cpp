// INTERACTION formats: CSV parse rate (MB/s) on a synthetic challenge file and a synthetic raw track file,
// tokenizer-only rate, lanelet2 map load time (synthetic multi-lane grid and the real test map), lane graph
// and DFS-candidate build time.
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "dyngraph/forecast/interaction.hpp"
#include "dyngraph/forecast/lane_graph.hpp"

using namespace dyngraph::forecast;
using namespace dyngraph::forecast::interaction;

namespace {
// `cases` cases of 40 frames; 16 cars and 4 pedestrians per case; values with realistic digit counts.
std::string synthetic_challenge_csv(int cases) {
  std::string out = "case_id,track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width\n";
  char buf[256];
  for (int c = 1; c <= cases; ++c)
    for (int a = 1; a <= 20; ++a)
      for (int f = 1; f <= 40; ++f) {
        const double x = 1000.0 + 3.1 * a + 0.973 * f, y = 950.0 + 0.417 * a - 0.113 * f;
        if (a <= 16)
          std::snprintf(buf, sizeof buf, "%d.0,%d,%d,%d,car,%.3f,%.3f,%.3f,%.3f,%.3f,%.2f,%.2f\n", c, a, f, 100 * f, x, y,
                        9.73, -1.13, -0.115, 4.5, 1.9);
        else
          std::snprintf(buf, sizeof buf, "%d.0,P%d,%d,%d,pedestrian/bicycle,%.3f,%.3f,%.3f,%.3f,,,\n", c, a, f, 100 * f, x,
                        y, 1.2, 0.3);
        out += buf;
      }
  return out;
}

std::string synthetic_track_file(int tracks, int frames) {
  std::string out = "track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width\n";
  char buf[256];
  for (int t = 1; t <= tracks; ++t)
    for (int f = 1; f <= frames; ++f) {
      std::snprintf(buf, sizeof buf, "%d,%d,%d,car,%.3f,%.3f,%.3f,%.3f,%.3f,%.2f,%.2f\n", t, f, 100 * f, 1000.0 + 0.5 * f,
                    950.0 + 0.1 * t, 5.0, 0.0, 0.0, 4.5, 1.9);
      out += buf;
    }
  return out;
}

// `roads` parallel roads of `lanes` lanes, each cut into `pieces` consecutive 25 m lanelets with 6-point bounds.
// Built in memory without topology; written as lanelet2 and read back, it has follows and left/right.
LaneMap synthetic_map(int roads, int lanes, int pieces) {
  LaneMap m;
  m.name = "synthetic";
  std::int64_t id = 1;
  for (int r = 0; r < roads; ++r)
    for (int l = 0; l < lanes; ++l)
      for (int p = 0; p < pieces; ++p) {
        Lane lane;
        lane.id = id++;
        // Bound k of road r, piece p: one way, shared by the lanes on either side of it.
        auto bound = [&](int k) {
          const double y = 3.5 * k;
          Polyline b(6, 2);
          for (int i = 0; i < 6; ++i) {
            const double x = 25.0 * p + 5.0 * i;
            b.row(i) << x, 40.0 * r + y + 0.2 * std::sin(x / 30.0);
          }
          return b;
        };
        lane.right.points = bound(l);
        lane.left.points = bound(l + 1);
        lane.right.source_id = 1000000 + (r * pieces + p) * (lanes + 1) + l;
        lane.left.source_id = lane.right.source_id + 1;
        lane.left.mark = l + 1 < lanes ? LaneMark::Dashed : LaneMark::RoadBorder;
        lane.right.mark = l > 0 ? LaneMark::Dashed : LaneMark::RoadBorder;
        lane.centerline = midpoint_centerline(lane.left.points, lane.right.points);
        m.lanes.push_back(std::move(lane));
      }
  m.validate();
  return m;
}

void BM_ChallengeCsvParse(benchmark::State& state) {
  const std::string text = synthetic_challenge_csv(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    ChallengeCsv csv = parse_challenge_csv(text, "synthetic_train.csv", "synthetic");
    benchmark::DoNotOptimize(csv);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(text.size()));
  state.counters["file_MB"] = static_cast<double>(text.size()) / 1e6;
}
BENCHMARK(BM_ChallengeCsvParse)->Arg(200)->Unit(benchmark::kMillisecond);

void BM_CsvTokenizeOnly(benchmark::State& state) {
  const std::string text = synthetic_challenge_csv(200);
  for (auto _ : state) {
    CsvReader r(text, "synthetic_train.csv");
    std::size_t fields = 0;
    while (r.next_record()) fields += r.fields().size();
    benchmark::DoNotOptimize(fields);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(text.size()));
}
BENCHMARK(BM_CsvTokenizeOnly)->Unit(benchmark::kMillisecond);

void BM_TrackFileParse(benchmark::State& state) {
  const std::string text = synthetic_track_file(400, 400);
  for (auto _ : state) {
    auto tracks = parse_track_file(text, "vehicle_tracks_000.csv");
    benchmark::DoNotOptimize(tracks);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(text.size()));
}
BENCHMARK(BM_TrackFileParse)->Unit(benchmark::kMillisecond);

void BM_ChallengeCsvFormat(benchmark::State& state) {
  const ChallengeCsv csv = parse_challenge_csv(synthetic_challenge_csv(200), "s_train.csv", "s");
  std::size_t bytes = 0;
  for (auto _ : state) {
    std::string out = format_challenge_csv(csv.cases, ChallengeKind::TrainVal);
    bytes = out.size();
    benchmark::DoNotOptimize(out);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(bytes));
}
BENCHMARK(BM_ChallengeCsvFormat)->Unit(benchmark::kMillisecond);

// Map load = XML parse + projection of every node + lanelet assembly, centrelines and topology.
void BM_Lanelet2MapLoadSynthetic(benchmark::State& state) {
  const std::string xml = format_lanelet2_osm(synthetic_map(10, 4, static_cast<int>(state.range(0))));
  std::size_t lanes = 0;
  for (auto _ : state) {
    LaneMap m = parse_lanelet2_osm(xml, "synthetic.osm", "synthetic");
    lanes = m.lanes.size();
    benchmark::DoNotOptimize(m);
  }
  state.counters["lanelets"] = static_cast<double>(lanes);
  state.counters["file_MB"] = static_cast<double>(xml.size()) / 1e6;
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(xml.size()));
}
BENCHMARK(BM_Lanelet2MapLoadSynthetic)->Arg(50)->Unit(benchmark::kMillisecond);

void BM_Lanelet2MapLoadRealTestMap(benchmark::State& state) {
  const auto path = std::filesystem::path(DYNGRAPH_DATA_DIR) / "interaction/maps/.TestScenarioForScripts.osm";
  for (auto _ : state) {
    LaneMap m = read_lanelet2_osm(path);
    benchmark::DoNotOptimize(m);
  }
}
BENCHMARK(BM_Lanelet2MapLoadRealTestMap)->Unit(benchmark::kMicrosecond);

void BM_LaneGraphAndCandidates(benchmark::State& state) {
  const LaneMap map = parse_lanelet2_osm(format_lanelet2_osm(synthetic_map(10, 4, 50)), "synthetic.osm", "synthetic");
  const Scenario sc = [&] {
    Scenario s;
    for (int a = 0; a < 40; ++a) {
      Agent agent;
      agent.id = std::to_string(a);
      agent.type = AgentType::Car;
      agent.states.assign(40, AgentState{});
      agent.valid.assign(40, 0);
      agent.states[9] = {30.0 * a, 40.0 * (a % 10) + 5.0, 10.0, 0.0, 0.0, 4.5, 1.9};
      agent.valid[9] = 1;
      s.agents.push_back(agent);
    }
    return s;
  }();
  std::size_t nodes = 0, candidates = 0;
  for (auto _ : state) {
    const LaneGraph g = build_lane_graph(map);
    const auto road = to_road_graph(g);
    const auto c = lane_candidates(g, road, sc);
    nodes = static_cast<std::size_t>(g.num_nodes());
    candidates = c.indices.size();
    benchmark::DoNotOptimize(c);
  }
  state.counters["lane_nodes"] = static_cast<double>(nodes);
  state.counters["candidates"] = static_cast<double>(candidates);
}
BENCHMARK(BM_LaneGraphAndCandidates)->Unit(benchmark::kMillisecond);
}  // namespace
