// progd bench end to end: the edge counts it reports for its synthetic road (hand-derived from bench_scene.hpp),
// the phases of a training step, and the refusal of a training step on several scenes at once.
#include <doctest/doctest.h>

#include <cstdio>
#include <string>
#include <vector>

#include <sys/wait.h>

#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace {

struct Run {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

Run run_bench(const std::vector<std::string>& args) {
  std::string cmd = std::string("\"") + dyngraph::testing::progd_executable() + "\" bench";
  for (const auto& a : args) cmd += " " + a;
  Run r;
  FILE* pipe = popen((cmd + " 2>&1").c_str(), "r");
  REQUIRE(pipe != nullptr);
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) r.output += buffer;
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// The JSON object progd bench prints on its last line.
nlohmann::json figures(const Run& r) {
  REQUIRE(r.exit_code == 0);
  const auto end = r.output.find_last_not_of('\n');
  const auto begin = r.output.rfind('\n', end);
  return nlohmann::json::parse(r.output.substr(begin == std::string::npos ? 0 : begin + 1, end + 1));
}

// 2 cars (1 to predict) on 40 lane nodes: two lanelets of 20 nodes side by side (rows 0 and 1 of the road), the
// first row's left neighbour being the second.
const std::vector<std::string> kTinyScene = {"--preset", "small", "--agents", "2", "--interesting", "1", "--lanes", "40",
                                             "--repeat", "1"};

}  // namespace

TEST_CASE("progd bench: the edges of its straight road, counted by hand") {
  const nlohmann::json out = figures(run_bench(kTinyScene));
  CHECK(out.at("lane_nodes") == 40);
  CHECK(out.at("phases").is_null());
  // The test is built with the same flags as progd (every program of the project gets the same ones).
#ifdef EIGEN_USE_BLAS
  CHECK(out.at("products") == "OpenBLAS");
#else
  CHECK(out.at("products") == "Eigen");
#endif
  const nlohmann::json& e = out.at("edges");
  // Each lanelet of 20 nodes chains them by 19 predecessor (and 19 successor) edges; the lanelets are in
  // different rows, so none follows the other. Lane changes: each of the 20 nodes of row 0 has a left edge,
  // each of row 1 a right one.
  for (const char* graph : {"lane_graph", "fusion_graph"}) {
    CAPTURE(graph);
    CHECK(e.at(graph).at("lane->predecessor->lane") == 38);
    CHECK(e.at(graph).at("lane->successor->lane") == 38);
    CHECK(e.at(graph).at("lane->left->lane") == 20);
    CHECK(e.at(graph).at("lane->right->lane") == 20);
  }
  // One polyline per lanelet: one left and one right edge between them, no predecessor.
  CHECK(e.at("polyline_graph").at("polyline->predecessor->polyline") == 0);
  CHECK(e.at("polyline_graph").at("polyline->left->polyline") == 1);
  CHECK(e.at("polyline_graph").at("polyline->right->polyline") == 1);
  // The decoder connects the targets of one (scenario, mode) with each other: one target, no agent->agent edge.
  CHECK(e.at("decoder_snapshots").at("agent->near->agent") == 0);
  // Every candidate lane of a car is one lane->agent and one agent->lane edge.
  CHECK(e.at("fusion_graph").at("lane->candidate->agent") == e.at("fusion_graph").at("agent->candidate->lane"));
}

TEST_CASE("progd bench --train: a training step's phases; one scene only") {
  std::vector<std::string> args = kTinyScene;
  args.push_back("--train");
  const nlohmann::json out = figures(run_bench(args));
  CHECK(out.at("train") == true);
  for (const char* phase : {"forward_ms", "backward_ms", "update_ms", "forward_cpu_ms", "backward_cpu_ms", "update_cpu_ms"}) {
    CAPTURE(phase);
    CHECK(out.at("phases").at(phase).get<double>() >= 0.0);
  }
  args.insert(args.end(), {"--scenes", "2"});
  const Run refused = run_bench(args);
  CHECK(refused.exit_code != 0);
  CHECK(refused.output.find("--scenes 1") != std::string::npos);
}
