// run_progressive on the scripted decoder of progressive_fixtures.hpp (call order, coordinates, recorded
// snapshots, static_first, errors), and gradients through a small HeteroConv decoder.
#include <doctest/doctest.h>

#include <random>
#include <string>
#include <utility>
#include <vector>

#include "dyngraph/autodiff/check_gradients.hpp"
#include "dyngraph/autodiff/shape.hpp"
#include "dyngraph/mp/hetero_conv.hpp"
#include "dyngraph/nn/linear.hpp"
#include "progressive_fixtures.hpp"

using namespace dyngraph;
using namespace progressive_test;

namespace {

using Pairs = std::vector<std::pair<Index, Index>>;  // (src, dst)

template <class R>
Pairs pairs_of(const HeteroGraph<Scene, double>& g) {
  Pairs out;
  const auto& e = g.edges<R>();
  for (std::size_t k = 0; k < e.src().size(); ++k) out.emplace_back(e.src()[k], e.dst()[k]);
  return out;
}

// c_p of the script: particle 1 at x = 4 - p.
Coordinates start_of(Index p) { return initial_coordinates() + motion(static_cast<double>(p)); }
// The coarse coordinates of snapshot p: particle 1 at x = 4 - p - 0.5.
Coordinates coarse_of(Index p) { return start_of(p) + motion(0.5); }

std::string message_of(const auto& call) {
  try {
    call();
  } catch (const Error& e) {
    return e.what();
  }
  return "<no Error>";
}

}  // namespace

TEST_CASE("run_progressive calls construct, enter, coarse, update, between, refine in order with the right coordinates") {
  std::vector<Call> log;
  ad::Tape<double> tape;
  const auto result = mp::run_progressive(tape, scripted_stages(log), 3, 5, initial_coordinates(), zero_features(tape));
  const std::vector<std::string> order{"construct", "enter", "coarse", "update", "between", "refine"};
  REQUIRE(log.size() == 18);
  for (Index p = 0; p < 3; ++p) {
    CAPTURE(p);
    for (std::size_t k = 0; k < order.size(); ++k) {
      const Call& c = log[static_cast<std::size_t>(p) * order.size() + k];
      CHECK(c.stage == order[k]);
      CHECK(c.p == p);
    }
    const Call* calls = &log[static_cast<std::size_t>(p) * order.size()];
    CHECK(calls[0].coords == start_of(p));   // construct from c_p
    CHECK(calls[2].coords == start_of(p));   // coarse on G_p
    CHECK(calls[2].start == start_of(p));
    CHECK(calls[3].coords == coarse_of(p));  // update from the coarse coordinates
    CHECK(calls[5].coords == coarse_of(p));  // refine on G'_p ...
    CHECK(calls[5].start == start_of(p));    // ... still from c_p
    CHECK(result.coarse[static_cast<std::size_t>(p)].coordinates == coarse_of(p));
    CHECK(result.refined[static_cast<std::size_t>(p)].coordinates == start_of(p + 1));
  }
  // x_{p+1} = 2 (x_p + 11) + 1 from x_0 = 0; the coarse features are x_p + 11.
  const double refined[] = {23, 69, 161}, coarse[] = {11, 34, 80};
  for (std::size_t p = 0; p < 3; ++p) {
    for (std::size_t t = 0; t < Scene::num_node_types; ++t) {
      CHECK((result.refined[p].features.at(t).value().array() == refined[p]).all());
      CHECK((result.coarse[p].features.at(t).value().array() == coarse[p]).all());
    }
    CHECK(RowMatrix<double>(result.refined[p].output.value()) == RowMatrix<double>(motion(1.0)));
  }
}

TEST_CASE("the recorded sequence holds G_p and G'_p with their intervals, coordinates and hand-checked edges") {
  std::vector<Call> log;
  ad::Tape<double> tape;
  const auto result = mp::run_progressive(tape, scripted_stages(log), 3, 5, initial_coordinates(), zero_features(tape));
  const auto& seq = result.snapshots;
  REQUIRE(seq.size() == 6);
  const Pairs none, both{{1, 0}, {0, 1}}, lane{{0, 1}};
  const Pairs near[] = {none, none, none, both, both, both};
  const Pairs lanes[] = {none, lane, lane, lane, none, none};
  for (Index k = 0; k < 6; ++k) {
    CAPTURE(k);
    const Index p = k / 2;
    const auto& s = seq[k];
    CHECK(s.index() == k);
    CHECK(s.interval() == TimeInterval{5 * p + 1, 5 * p + 5});
    CHECK(s.nodes<Particle>().coordinates() == (k % 2 == 0 ? start_of(p) : coarse_of(p)));
    CHECK(pairs_of<ParticleNear>(s) == near[k]);
    CHECK(pairs_of<LaneToParticle>(s) == lanes[k]);
  }
  CHECK(mp::progressive_snapshot_name(0) == "G1");
  CHECK(mp::progressive_snapshot_name(5) == "G'3");

  // Without recording: the same decoding, no snapshots.
  std::vector<Call> quiet_log;
  const auto quiet =
      mp::run_progressive(tape, scripted_stages(quiet_log), 3, 5, initial_coordinates(), zero_features(tape), false);
  CHECK(quiet.snapshots.empty());
  REQUIRE(quiet.refined.size() == 3);
  CHECK(quiet.refined[2].coordinates == start_of(3));
  CHECK(quiet_log.size() == log.size());
}

TEST_CASE("without update and between the loop builds G'_p with construct and refines the coarse features") {
  std::vector<Call> log;
  auto stages = scripted_stages(log);
  stages.update = nullptr;
  stages.between = nullptr;
  stages.enter = nullptr;
  ad::Tape<double> tape;
  const auto result = mp::run_progressive(tape, stages, 2, 4, initial_coordinates(), zero_features(tape));
  REQUIRE(log.size() == 8);
  const std::vector<std::string> order{"construct", "coarse", "construct", "refine"};
  for (std::size_t k = 0; k < log.size(); ++k) CHECK(log[k].stage == order[k % 4]);
  CHECK(log[2].coords == coarse_of(0));
  CHECK(log[6].coords == coarse_of(1));
  // Identity enter and between: each step adds 1, so x_p = 2p.
  CHECK((result.refined[1].features.get<Particle>().value().array() == 4.0).all());
  CHECK(result.snapshots[3].interval() == TimeInterval{5, 8});
}

TEST_CASE("without a coarse stage the loop is single-scale: refine on G_p, no G'_p") {
  std::vector<Call> log;
  auto stages = scripted_stages(log);
  stages.coarse = nullptr;
  ad::Tape<double> tape;
  const auto result = mp::run_progressive(tape, stages, 3, 5, initial_coordinates(), zero_features(tape));
  REQUIRE(log.size() == 9);
  const std::vector<std::string> order{"construct", "enter", "refine"};
  for (std::size_t k = 0; k < log.size(); ++k) CHECK(log[k].stage == order[k % 3]);
  for (Index p = 0; p < 3; ++p) {
    const Call* calls = &log[static_cast<std::size_t>(p) * 3];
    CHECK(calls[0].coords == start_of(p));  // construct from c_p
    CHECK(calls[2].coords == start_of(p));  // refine on G_p
    CHECK(result.refined[static_cast<std::size_t>(p)].coordinates == start_of(p + 1));
  }
  CHECK(result.coarse.empty());
  REQUIRE(result.snapshots.size() == 3);
  CHECK(result.snapshots[2].interval() == TimeInterval{11, 15});
  CHECK(result.snapshots[2].nodes<Particle>().coordinates() == start_of(2));
}

TEST_CASE("static_first: G_0 and the initial coordinates for every snapshot, while the decoded state moves on") {
  std::vector<Call> log;
  auto stages = scripted_stages(log);
  stages.graphs = mp::ProgressiveGraphs::static_first;
  ad::Tape<double> tape;
  const auto result = mp::run_progressive(tape, stages, 3, 5, initial_coordinates(), zero_features(tape));
  Index constructs = 0, updates = 0;
  for (const Call& c : log) {
    constructs += c.stage == "construct";
    updates += c.stage == "update";
    if (c.stage == "coarse" || c.stage == "refine") {
      CHECK(c.coords == initial_coordinates());  // the steps see G_0 ...
      CHECK(c.start == start_of(c.p));           // ... but predict from the decoded c_p
    }
  }
  CHECK(constructs == 1);
  CHECK(updates == 0);
  CHECK(result.refined[2].coordinates == start_of(3));
  REQUIRE(result.snapshots.size() == 6);
  for (Index k = 0; k < 6; ++k) {
    CHECK(result.snapshots[k].nodes<Particle>().coordinates() == initial_coordinates());
    CHECK(result.snapshots[k].num_edges<ParticleNear>() == 0);
    CHECK(result.snapshots[k].num_edges<LaneToParticle>() == 0);
    CHECK(result.snapshots[k].interval().first_step == 5 * (k / 2) + 1);
  }
}

TEST_CASE("run_progressive reports a wrong node or coordinate count with p, missing stages and bad sizes") {
  std::vector<Call> log;
  ad::Tape<double> tape;
  const Features<double> x0 = zero_features(tape);
  auto stages = scripted_stages(log);
  stages.construct = [](Index p, const Coordinates& c) {
    return scene_graph<double>(p == 1 ? Coordinates(c.topRows(2)) : c);
  };
  CHECK(message_of([&] { mp::run_progressive(tape, stages, 3, 5, initial_coordinates(), x0); }) ==
        "run_progressive: snapshot p = 1: construct gave a graph with 2 'particle' nodes; expected 3, one per "
        "coordinate row");
  stages = scripted_stages(log);
  stages.update = [](Index, const HeteroGraph<Scene, double>&, const Coordinates& c) {
    return scene_graph<double>(c.topRows(1));
  };
  CHECK(message_of([&] { mp::run_progressive(tape, stages, 3, 5, initial_coordinates(), x0); }) ==
        "run_progressive: snapshot p = 0: update gave a graph with 1 'particle' nodes; expected 3, one per "
        "coordinate row");
  stages = scripted_stages(log);
  const auto refine = stages.refine;
  stages.refine = [&](ad::Tape<double>& t, Index p, const HeteroGraph<Scene, double>& g, const Features<double>& x,
                      const Coordinates& start) {
    auto r = refine(t, p, g, x, start);
    if (p == 2) r.coordinates.conservativeResize(4, 2);
    return r;
  };
  CHECK(message_of([&] { mp::run_progressive(tape, stages, 3, 5, initial_coordinates(), x0); }) ==
        "run_progressive: snapshot p = 2: the refine step gave 4 coordinate rows; expected 3, one per 'particle' "
        "node");
  stages = scripted_stages(log);
  stages.refine = nullptr;
  CHECK(message_of([&] { mp::run_progressive(tape, stages, 3, 5, initial_coordinates(), x0); }) ==
        "run_progressive: the stages construct and refine are required");
  stages = scripted_stages(log);
  CHECK(message_of([&] { mp::run_progressive(tape, stages, 3, 0, initial_coordinates(), x0); }) ==
        "run_progressive: num_snapshots = 3, steps_per_snapshot = 0; expected num_snapshots >= 0 and "
        "steps_per_snapshot >= 1");
  // P = 0 decodes nothing.
  const auto empty = mp::run_progressive(tape, stages, 0, 5, initial_coordinates(), x0);
  CHECK(empty.refined.empty());
  CHECK(empty.snapshots.empty());
}

TEST_CASE("gradients flow through the loop: check_gradients over a HeteroConv coarse / refine pair") {
  // The coordinates follow the script (not the heads), so the graphs are piecewise constant in the inputs and
  // finite differences see the same edges; the gradients run through the features from snapshot to snapshot.
  mp::HeteroConvOptions o;
  o.in_dims = {3, 2};
  o.out_dim = 3;
  o.hidden = 4;
  o.relation.aggregation = mp::Aggregation::Sum;
  o.relation.edge_attr_dim = 1;  // the distance the edge builders attach
  ad::ParameterStore<double> store;
  nn::Rng rng(11);
  const mp::HeteroConv<Scene, double> coarse_conv(store, "coarse", o, rng), refine_conv(store, "refine", o, rng);
  const nn::Linear<double> coarse_head(store, "coarse_head", 3, 2, rng), refine_head(store, "refine_head", 3, 2, rng);

  // Each step: its layer, then its head on the particles; lane features are reset to the embedding before each.
  const auto make_stages = [&](const ad::Var<double>& lane_embedding) {
    Stages<double> s;
    s.construct = [](Index, const Coordinates& c) { return scene_graph<double>(c); };
    const auto step = [&lane_embedding](const mp::HeteroConv<Scene, double>& conv, const nn::Linear<double>& head,
                                        double fraction) {
      return [&conv, &head, &lane_embedding, fraction](ad::Tape<double>& tape, Index, const HeteroGraph<Scene, double>& g,
                                                       const Features<double>& x, const Coordinates& start) {
        Features<double> in = x;
        in.get<Lane>() = lane_embedding;
        Features<double> z = conv.forward(tape, g, in);
        const ad::Var<double> out = head.forward(tape, z.get<Particle>());
        return mp::StepResult<Scene, double>{z, out, Coordinates(start + motion(fraction))};
      };
    };
    s.coarse = step(coarse_conv, coarse_head, 0.5);
    s.refine = step(refine_conv, refine_head, 1.0);
    return s;
  };
  std::mt19937_64 data(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  RowMatrix<double> particles(3, 3), lanes(1, 2);
  for (Index k = 0; k < particles.size(); ++k) particles.data()[k] = u(data);
  for (Index k = 0; k < lanes.size(); ++k) lanes.data()[k] = u(data);
  for (const bool record : {true, false}) {
    CAPTURE(record);
    const auto r = ad::check_gradients(
        [&](ad::Tape<double>& tape, const std::vector<ad::Var<double>>& in) {
          Features<double> x0;
          x0.get<Particle>() = in[0];
          x0.get<Lane>() = in[1];
          const auto result = mp::run_progressive(tape, make_stages(in[1]), 3, 5, initial_coordinates(), x0, record);
          std::vector<ad::Var<double>> outputs;
          for (std::size_t p = 0; p < 3; ++p) {
            outputs.push_back(result.coarse[p].output);
            outputs.push_back(result.refined[p].output);
          }
          return ad::concat_rows(outputs);
        },
        {particles, lanes}, &store);
    CHECK_MESSAGE(r.ok, r.report);
  }
}
