// The reference user file of `./dev build-cost`: one translation unit of a small downstream forecaster, written
// the way a user of the installed package would (dyngraph::forecast, module headers, <dyngraph/...> includes).
// Its compile time and peak memory are the build-cost figure of docs/performance.md; keep it typical rather than
// minimal, and change it only together with that table.
//
// It reads one INTERACTION case (challenge CSV + lanelet2 map), builds one snapshot per scenario (agents at the
// present step, agent->agent radius edges, lane->agent edges to each agent's DFS candidates, the lane graph),
// collates them, runs two HeteroConv layers that predict every agent's mean velocity over the future, trains
// them with Adam for a few steps, and scores the constant-velocity rollout of the prediction with the
// INTERACTION metrics.
//
// usage: reference_forecaster CHALLENGE_CSV LANELET2_OSM [--steps N]
//   (`progd generate --out DIR` writes such a pair)
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <dyngraph/autodiff.hpp>
#include <dyngraph/core.hpp>
#include <dyngraph/edges.hpp>
#include <dyngraph/forecast/interaction.hpp>
#include <dyngraph/forecast/lane_graph.hpp>
#include <dyngraph/forecast/metrics.hpp>
#include <dyngraph/forecast/scene_frame.hpp>
#include <dyngraph/mp.hpp>
#include <dyngraph/optim.hpp>

namespace fc = dyngraph::forecast;
namespace ad = dyngraph::ad;
namespace mp = dyngraph::mp;
using dyngraph::Index;

struct Car { static constexpr std::string_view name = "car"; };
struct Near { static constexpr std::string_view name = "near"; };
struct OnLane { static constexpr std::string_view name = "on_lane"; };
using CarNear = dyngraph::Relation<Car, Near, Car>;
using LaneToCar = dyngraph::Relation<fc::LaneNode, OnLane, Car>;
using Scene = dyngraph::Schema<dyngraph::NodeTypes<Car, fc::LaneNode>,
                               dyngraph::Relations<CarNear, LaneToCar, fc::LanePredecessor, fc::LaneSuccessor,
                                                   fc::LaneLeft, fc::LaneRight>>;
using SceneGraph = dyngraph::HeteroGraph<Scene, float>;

namespace {

constexpr double kNearRadius = 30.0;   // metres
constexpr double kLaneRadius = 10.0;   // metres
constexpr Index kHidden = 32;

struct Example {
  SceneGraph graph;
  dyngraph::RowMatrix<float> future_velocity;  // N x 2, m/s: mean velocity over the future, scene frame
  fc::Scenario scene;                          // the scenario in its scene frame
  std::vector<Index> agents;                   // rows of `graph` -> agents of `scene`
};

// Agents valid at the present step and over the whole future; features = present velocity (m/s).
Example make_example(const fc::Scenario& world) {
  Example ex;
  const fc::SceneFrame frame = fc::interaction_scene_frame(world);
  ex.scene = frame.scenario(world);
  const fc::Scenario& sc = ex.scene;
  const Index present = sc.split.present_step(), last = sc.num_steps() - 1;
  for (Index a = 0; a < sc.num_agents(); ++a) {
    const fc::Agent& agent = sc.agents[static_cast<std::size_t>(a)];
    if (agent.is_valid(present) && agent.is_valid(last)) ex.agents.push_back(a);
  }
  const Index n = static_cast<Index>(ex.agents.size());
  dyngraph::Coordinates xy(n, 2);
  dyngraph::RowMatrix<float> velocity(n, 2);
  ex.future_velocity.resize(n, 2);
  const double horizon = static_cast<double>(last - present) * sc.split.dt;
  for (Index i = 0; i < n; ++i) {
    const fc::Agent& agent = sc.agents[static_cast<std::size_t>(ex.agents[static_cast<std::size_t>(i)])];
    const fc::AgentState& now = agent.at(present);
    const fc::AgentState& end = agent.at(last);
    xy.row(i) << now.x, now.y;
    velocity.row(i) << static_cast<float>(now.vx), static_cast<float>(now.vy);
    ex.future_velocity.row(i) << static_cast<float>((end.x - now.x) / horizon),
        static_cast<float>((end.y - now.y) / horizon);
  }
  const fc::LaneGraph lanes = fc::build_lane_graph(*sc.map);
  const dyngraph::CandidateLists candidates = fc::lane_candidates(lanes, fc::to_road_graph(lanes), sc);
  dyngraph::CandidateLists restricted;
  restricted.offsets.push_back(0);
  for (const Index a : ex.agents) {
    const auto list = candidates.list(a);
    restricted.indices.insert(restricted.indices.end(), list.begin(), list.end());
    restricted.offsets.push_back(static_cast<Index>(restricted.indices.size()));
  }
  fc::assign_lane_graph(ex.graph, lanes);
  ex.graph.set_nodes<Car>(dyngraph::NodeStore<float>::with_coordinates(xy, velocity));
  ex.graph.set_edges<CarNear>(dyngraph::to_relation_store<float>(
      dyngraph::radius_edges(xy, {.radius = kNearRadius}, dyngraph::SelfLoops::excluded)));
  ex.graph.set_edges<LaneToCar>(dyngraph::to_relation_store<float>(
      dyngraph::candidate_radius_edges(lanes.centers, xy, restricted, {.radius = kLaneRadius})));
  ex.graph.validate();
  return ex;
}

class Forecaster {
public:
  Forecaster(ad::ParameterStore<float>& store, dyngraph::nn::Rng& rng)
      : first_(store, "encoder", options({2, fc::kLaneNodeFeatureCount}, kHidden), rng),
        second_(store, "decoder", options({kHidden, kHidden}, 2), rng) {}

  // N_car x 2 predicted mean future velocity (m/s).
  ad::Var<float> forward(ad::Tape<float>& tape, const SceneGraph& g) const {
    auto h = first_.forward(tape, g, mp::input_features(tape, g));
    h.get<Car>() = ad::relu(h.get<Car>());
    h.get<fc::LaneNode>() = ad::relu(h.get<fc::LaneNode>());
    return second_.forward(tape, g, h).get<Car>();
  }

private:
  static mp::HeteroConvOptions options(std::vector<Index> in_dims, Index out_dim) {
    mp::HeteroConvOptions o;
    o.in_dims = std::move(in_dims);
    o.out_dim = out_dim;
    o.hidden = kHidden;
    o.relation.aggregation = mp::Aggregation::Max;
    return o;
  }
  mp::HeteroConv<Scene, float> first_, second_;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: reference_forecaster CHALLENGE_CSV LANELET2_OSM [--steps N]\n";
    return 2;
  }
  const int steps = argc >= 5 && std::string_view(argv[3]) == "--steps" ? std::atoi(argv[4]) : 20;
  try {
    const auto map = std::make_shared<const fc::LaneMap>(fc::interaction::read_lanelet2_osm(argv[2]));
    std::vector<Example> examples;
    for (fc::Scenario& sc : fc::interaction::read_challenge_csv(argv[1]).cases) {
      sc.map = map;
      Example ex = make_example(sc);
      if (!ex.agents.empty()) examples.push_back(std::move(ex));
    }
    std::vector<SceneGraph> graphs;
    for (const Example& ex : examples) graphs.push_back(ex.graph);
    const auto batch = dyngraph::collate(graphs);
    dyngraph::RowMatrix<float> target(batch.graph.num_nodes<Car>(), 2);
    for (std::size_t g = 0; g < examples.size(); ++g)
      target.middleRows(batch.node_offsets<Car>()[g], examples[g].future_velocity.rows()) =
          examples[g].future_velocity;

    ad::ParameterStore<float> store;
    dyngraph::nn::Rng rng(1);
    const Forecaster model(store, rng);
    dyngraph::optim::Adam<float> adam({.lr = 1e-3});
    ad::Tape<float> tape;
    for (int step = 0; step < steps; ++step) {
      tape.reset();
      store.zero_grad();
      const ad::Var<float> loss =
          ad::mean(ad::square(ad::sub(model.forward(tape, batch.graph), tape.constant_ref(target))));
      tape.backward(loss);
      dyngraph::optim::clip_grad_norm(store, 1.0);
      adam.step(store);
      if (step % 5 == 0 || step + 1 == steps) std::cout << "step " << step << ": loss " << loss.value()(0, 0) << "\n";
    }

    tape.reset();
    ad::NoGradGuard<float> no_grad(tape);
    const dyngraph::RowMatrix<float> velocity = model.forward(tape, batch.graph).value();
    std::vector<fc::InteractionCaseMetrics> metrics;
    for (std::size_t g = 0; g < examples.size(); ++g) {
      const Example& ex = examples[g];
      const fc::Scenario& sc = ex.scene;
      const Index present = sc.split.present_step(), T = sc.split.future_steps;
      fc::Prediction p = fc::Prediction::zeros(sc.id, ex.agents, 1, T);
      const auto rows = batch.rows_of<Car>(velocity, static_cast<Index>(g));
      for (Index n = 0; n < p.num_agents(); ++n) {
        const fc::AgentState& now = sc.agents[static_cast<std::size_t>(ex.agents[static_cast<std::size_t>(n)])].at(present);
        for (Index t = 0; t < T; ++t) {
          const double time = static_cast<double>(t + 1) * sc.split.dt;
          p.positions.row(p.row(0, n, t)) << now.x + time * rows(n, 0), now.y + time * rows(n, 1);
        }
      }
      metrics.push_back(fc::evaluate_interaction_case(sc, p, fc::InteractionVariant::Fjmp));
    }
    const fc::InteractionSummary summary = fc::summarize_interaction(metrics, fc::InteractionVariant::Fjmp);
    std::cout << summary.num_cases << " cases, " << summary.num_agents << " agents: minJointADE "
              << summary.min_joint_ade << " m, minJointFDE " << summary.min_joint_fde << " m\n";
  } catch (const std::exception& e) {
    std::cerr << "reference_forecaster: " << e.what() << "\n";
    return 1;
  }
}
