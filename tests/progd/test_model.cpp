// The ProgD model: configuration, shapes and snapshots, gradients, training, persistence, ablations, inputs
// a user will throw at it (one target, pedestrians, missing steps, no lanes, no map) and the real fixtures.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "dyngraph/forecast/av2.hpp"
#include "dyngraph/forecast/baselines/constant_velocity.hpp"
#include "dyngraph/forecast/dataset_loader.hpp"
#include "dyngraph/forecast/interaction.hpp"
#include "dyngraph/io/checkpoint.hpp"
#include "dyngraph/optim.hpp"
#include "progd_fixtures.hpp"
#include "test_support.hpp"

using namespace progd;
using progd::testing::batch_of;
using progd::testing::synthetic_cases;
using progd::testing::tiny_config;
namespace fc = dyngraph::forecast;

namespace {

// One Adam step on the batch; returns the loss before the step.
template <class Scalar>
double train_step(const Model<Scalar>& model, ad::ParameterStore<Scalar>& store, dyngraph::optim::Adam<Scalar>& adam,
                  const SceneBatch<Scalar>& batch) {
  ad::Tape<Scalar> tape;
  store.zero_grad();
  const auto out = model.forward(tape, batch);
  const auto loss = model.loss(batch, out);
  tape.backward(loss.total);
  adam.step(store);
  return static_cast<double>(loss.total.value()(0, 0));
}

std::string config_error(const std::string& json) {
  try {
    config_from_json_text(json);
  } catch (const dyngraph::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("config: presets, JSON round trip and errors that name the key") {
  const Config inter = interaction_preset();
  CHECK(inter.hidden == 256);
  CHECK(inter.modes == 6);
  CHECK(inter.num_snapshots() == 3);
  CHECK(av2_preset().agent_encoder.layers == 4);
  CHECK(av2_preset().future_steps == 60);
  CHECK(small_preset().hidden == 64);
  for (const char* name : {"interaction", "av2", "small"}) CHECK_NOTHROW(preset(name).validate());
  CHECK_THROWS_WITH_AS(preset("huge"), doctest::Contains("huge"), dyngraph::Error);

  Config c = small_preset();
  c.decoder.agent_radius_m = 30.0;
  c.loss.marginal = 0.2;
  c.steps_per_snapshot = 5;
  const Config back = config_from_json(to_json(c));
  CHECK(to_json(back) == to_json(c));
  CHECK(back.decoder.agent_radius_m == 30.0);
  CHECK(back.steps_per_snapshot == 5);

  CHECK(config_error(R"({"decoder": {"lane_radius": 3}})").find("decoder.lane_radius") != std::string::npos);
  CHECK(config_error(R"({"hidden": "64"})").find("'hidden' must be an integer") != std::string::npos);
  CHECK(config_error(R"({"steps_per_snapshot": 7})").find("steps_per_snapshot") != std::string::npos);
  CHECK(config_error(R"({"decoder": {"graphs": "sometimes"}})").find("decoder.graphs") != std::string::npos);
  CHECK(config_error(R"({"hidden": 60, "agent_encoder": {"heads": 8}})").find("agent_encoder.heads") != std::string::npos);
  CHECK(config_error(R"({"preset": "small",)").find("byte") != std::string::npos);
  CHECK(config_error(R"({"ablation": 9})").find("ablation") != std::string::npos);

  const Config a7 = config_from_json_text(R"({"preset": "small", "ablation": 7})");
  CHECK_FALSE(a7.decoder.agent_agent);
  CHECK(a7.decoder.lane_agent);
  CHECK_FALSE(a7.decoder.multiscale);
  const Config a2 = config_from_json_text(R"({"ablation": 2})");
  CHECK_FALSE(a2.decoder.temporal_module);
  CHECK(a2.decoder.graphs == DecoderGraphs::none);
}

TEST_CASE("model: output shapes, snapshot sequence, and the edges of G_p and G'_p") {
  const Config c = tiny_config();
  const auto cases = synthetic_cases(c, 3);
  const SceneBatch<float> b = batch_of(c, cases);
  ad::ParameterStore<float> store;
  const Model<float> model(store, c);
  ad::Tape<float> tape;
  const auto out = model.forward(tape, b, {.record_snapshots = true});
  const Index R = c.modes * b.num_targets(), Tf = c.future_steps, P = c.num_snapshots(), tau = c.steps_per_snapshot;
  CHECK(out.joint.rows() == R);
  CHECK(out.joint.cols() == 2 * Tf);
  CHECK(out.coarse.rows() == R);
  CHECK(out.coarse.cols() == 4 * P);
  CHECK(out.marginal.rows() == R);
  CHECK(out.marginal.cols() == 2 * Tf);
  CHECK(out.logits.rows() == b.num_scenarios());
  CHECK(out.logits.cols() == c.modes);
  CHECK(out.joint.value().allFinite());
  REQUIRE(out.snapshots.size() == 2 * P);

  const std::vector<Index> blocks = b.replication.block_offsets();
  Index expected_agent_edges = 0;
  for (std::size_t k = 0; k + 1 < blocks.size(); ++k) {
    const Index m = blocks[k + 1] - blocks[k];
    expected_agent_edges += m * (m - 1);
  }
  const auto lanes = b.lane_graph.nodes<LaneNode>().coordinates();
  for (Index s = 0; s < 2 * P; ++s) {
    const auto& snap = out.snapshots[s];
    const Index p = s / 2;
    CHECK(snap.interval().first_step == tau * p + 1);
    CHECK(snap.interval().last_step == tau * (p + 1));
    const Coordinates& agents = snap.nodes<AgentNode>().coordinates();
    REQUIRE(agents.rows() == R);
    // Where the agents are: c_i,p-1 in G_p (the present for p = 1, else the refined position at t = tau (p - 1)),
    // the coarse last point in G'_p.
    for (Index r = 0; r < R; ++r) {
      Eigen::RowVector2d expected;
      if (s % 2 == 1)
        expected = out.coarse.value().row(r).segment(4 * p + 2, 2).cast<double>();
      else if (p == 0)
        expected = b.target_positions.row(b.replication.source_rows()[static_cast<std::size_t>(r)]);
      else
        expected = out.joint.value().row(r).segment(2 * (tau * p - 1), 2).cast<double>();
      CHECK((agents.row(r) - expected).norm() < 1e-5);
    }
    // agent->agent: fully connected inside each (scenario, mode) block, nothing across blocks.
    const auto& aa = snap.edges<AgentToAgent>();
    CHECK(aa.num_edges() == expected_agent_edges);
    for (Index e = 0; e < aa.num_edges(); ++e) {
      const Index u = aa.src()[static_cast<std::size_t>(e)], v = aa.dst()[static_cast<std::size_t>(e)];
      const auto block = [&](Index r) { return std::upper_bound(blocks.begin(), blocks.end(), r) - blocks.begin(); };
      CHECK(block(u) == block(v));
      CHECK(u != v);
    }
    // lane->agent: exactly the DFS candidates strictly within 15 m (L1) of the agent.
    const auto& la = snap.edges<LaneToAgent>();
    std::set<std::pair<Index, Index>> got;
    for (Index e = 0; e < la.num_edges(); ++e) got.emplace(la.src()[static_cast<std::size_t>(e)], la.dst()[static_cast<std::size_t>(e)]);
    std::set<std::pair<Index, Index>> want;
    for (Index r = 0; r < R; ++r)
      for (Index l : b.replicated_candidates.list(r))
        if (std::abs(lanes(l, 0) - agents(r, 0)) + std::abs(lanes(l, 1) - agents(r, 1)) < c.decoder.lane_radius_m)
          want.emplace(l, r);
    CHECK(got == want);
  }
}

TEST_CASE("model: missing observed steps are masked, never read") {
  // Garbage in the history rows of missing steps must not change any output: the agent Transformer's key
  // padding mask keeps them out of every attention, and only the present row is read out.
  const Config c = tiny_config();
  auto cases = synthetic_cases(c, 2);
  for (auto& a : cases[0].agents) a.valid[0] = a.valid[2] = 0;
  SceneBatch<float> b = batch_of(c, cases);
  ad::ParameterStore<float> store;
  const Model<float> model(store, c);
  ad::Tape<float> tape;
  const RowMatrix<float> joint = model.forward(tape, b).joint.value();
  Index poisoned = 0;
  for (Index i = 0; i < b.history_padding.rows(); ++i)
    for (Index s = 0; s + 1 < c.observed_steps; ++s)
      if (b.history_padding(i, s)) {
        b.history.row(i * c.observed_steps + s).setConstant(1e3f);
        ++poisoned;
      }
  REQUIRE(poisoned > 0);
  tape.reset();
  CHECK(model.forward(tape, b).joint.value() == joint);
}

TEST_CASE("model: gradients of the whole loss match finite differences (double, tiny sizes)") {
  // Snapshot geometry is built from the values of the predicted positions and carries no gradient by design;
  // with static graphs (G_1 from the observed positions) the loss is the function the gradient is of.
  Config c = tiny_config();
  c.decoder.graphs = DecoderGraphs::static_first;
  // The lane-change map has left and right neighbours, so every road relation has edges.
  const auto cases = synthetic_cases(c, 2, dyngraph::forecast::synthetic::MapKind::LaneChange);
  const SceneBatch<double> b = batch_of<double>(c, cases);
  REQUIRE(b.has_future());
  ad::ParameterStore<double> store;
  const Model<double> model(store, c);
  auto loss_value = [&] {
    ad::Tape<double> tape;
    ad::NoGradGuard<double> no_grad(tape);
    return model.loss(b, model.forward(tape, b)).total.value()(0, 0);
  };
  {
    ad::Tape<double> tape;
    store.zero_grad();
    tape.backward(model.loss(b, model.forward(tape, b)).total);
  }
  // A directional derivative per parameter matrix: <grad, v> against (L(w + e v) - L(w - e v)) / 2e.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal;
  Index checked = 0, failed = 0;
  double worst = 0;
  std::string worst_name;
  for (auto& p : store) {
    if (!p.has_grad()) {  // counted below: every parameter must receive a gradient
      MESSAGE("no gradient: " << p.name);
      continue;
    }
    RowMatrix<double> v(p.value.rows(), p.value.cols());
    for (Index k = 0; k < v.size(); ++k) v.data()[k] = normal(rng);
    const double analytic = (p.grad.array() * v.array()).sum();
    const RowMatrix<double> w = p.value;
    const double eps = 1e-6;
    p.value = w + eps * v;
    const double up = loss_value();
    p.value = w - eps * v;
    const double down = loss_value();
    p.value = w;
    const double numeric = (up - down) / (2 * eps);
    const double error = std::abs(analytic - numeric) / std::max(std::abs(analytic) + std::abs(numeric), 1e-3);
    ++checked;
    if (error > 1e-4) ++failed;
    if (error > worst) {
      worst = error;
      worst_name = p.name;
    }
  }
  INFO("worst relative error " << worst << " at " << worst_name);
  CHECK(checked == store.size());
  CHECK(failed == 0);
}

TEST_CASE("model: a handful of scenarios overfit, and training is bit-for-bit reproducible") {
  Config c = tiny_config();
  c.hidden = 16;
  c.optimizer.learning_rate = 3e-3;
  const auto cases = synthetic_cases(c, 2);
  const SceneBatch<float> b = batch_of(c, cases);
  auto train = [&](int steps, double* first, double* last) {
    auto store = std::make_unique<ad::ParameterStore<float>>();
    const Model<float> model(*store, c);
    dyngraph::optim::Adam<float> adam({.lr = c.optimizer.learning_rate});
    for (int s = 0; s < steps; ++s) {
      const double loss = train_step(model, *store, adam, b);
      if (s == 0 && first) *first = loss;
      if (last) *last = loss;
    }
    return store;
  };
  double first = 0, last = 0;
  const auto trained = train(400, &first, &last);
  INFO("loss " << first << " -> " << last);
  CHECK(last < 0.05 * first);
  CHECK(last < 0.1);

  const auto a = train(5, nullptr, nullptr), b2 = train(5, nullptr, nullptr);
  for (Index i = 0; i < a->size(); ++i) CHECK(((*a)[i].value.array() == (*b2)[i].value.array()).all());
}

TEST_CASE("model: save -> load gives identical predictions") {
  const Config c = tiny_config();
  const auto cases = synthetic_cases(c, 2);
  dyngraph::testing::ScratchDir dir("progd-ckpt");
  Predictor original(c);
  // Move the weights away from their initial values so a reload from the seed alone would differ.
  for (auto& p : original.parameters()) p.value.array() += 0.01f;
  const auto path = dir.path() / "model.safetensors";
  dyngraph::io::save_checkpoint<float>(path, original.parameters(), nullptr, {});
  const Predictor loaded(c, path);
  for (const auto& s : cases) {
    const fc::Prediction p = original.predict(s), q = loaded.predict(s);
    CHECK(p.positions == q.positions);
    CHECK(p.probabilities == q.probabilities);
  }
}

TEST_CASE("model: the FusionGCN on the decoder's rows equals the full FusionGCN's rows (values and gradients)") {
  Config c = tiny_config();
  c.fusion.layers = 2;
  const auto cases = synthetic_cases(c, 2, dyngraph::forecast::synthetic::MapKind::LaneChange);
  const SceneBatch<double> b = batch_of<double>(c, cases);
  const std::vector<Index> lanes = decoder_read_lanes(b.replicated_candidates, b.num_lanes(), c.decoder);
  REQUIRE(!lanes.empty());
  REQUIRE(static_cast<Index>(lanes.size()) < b.num_lanes());
  for (std::size_t k = 0; k < b.replicated_candidates.indices.size(); ++k)
    CHECK(std::binary_search(lanes.begin(), lanes.end(), b.replicated_candidates.indices[k]));
  Config no_graphs = c;
  no_graphs.decoder.graphs = DecoderGraphs::none;
  CHECK(decoder_read_lanes(b.replicated_candidates, b.num_lanes(), no_graphs.decoder).empty());

  ad::ParameterStore<double> store;
  nn::Rng rng(4);
  const FusionGcn<double> fusion(store, "fusion", c, rng);
  std::mt19937_64 gen(9);
  std::normal_distribution<double> normal;
  const auto random = [&](Index rows, Index cols) {
    RowMatrix<double> m(rows, cols);
    for (Index i = 0; i < m.size(); ++i) m.data()[i] = normal(gen);
    return m;
  };
  const RowMatrix<double> agents = random(b.num_agents(), c.hidden), lane_x = random(b.num_lanes(), c.hidden);
  const RowMatrix<double> agent_cot = random(static_cast<Index>(b.targets.size()), c.hidden);
  const RowMatrix<double> lane_cot = random(static_cast<Index>(lanes.size()), c.hidden);
  // Outputs on the read rows and the gradients of <out, cotangent>: inputs first, then every parameter.
  const auto run = [&](bool read_rows) {
    store.zero_grad();
    ad::Tape<double> tape;
    dyngraph::mp::NodeFeatures<FusionSchema, double> x;
    x.get<AgentNode>() = tape.input(agents);
    x.get<LaneNode>() = tape.input(lane_x);
    const ad::Var<double> a_in = x.get<AgentNode>(), l_in = x.get<LaneNode>();
    auto y = read_rows ? fusion.forward(tape, b.fusion_graph, x, {.agents = b.targets, .lanes = lanes})
                       : fusion.forward(tape, b.fusion_graph, x);
    if (!read_rows) {
      y.get<AgentNode>() = ad::gather_rows(y.get<AgentNode>(), b.targets);
      y.get<LaneNode>() = ad::gather_rows(y.get<LaneNode>(), lanes);
    }
    tape.backward(ad::add(ad::sum(ad::mul(y.get<AgentNode>(), tape.constant(agent_cot))),
                          ad::sum(ad::mul(y.get<LaneNode>(), tape.constant(lane_cot)))));
    std::vector<RowMatrix<double>> r{y.get<AgentNode>().value(), y.get<LaneNode>().value(), a_in.grad(), l_in.grad()};
    for (const auto& p : store) r.push_back(p.has_grad() ? p.grad : RowMatrix<double>::Zero(p.value.rows(), p.value.cols()));
    return r;
  };
  const auto full = run(false), read = run(true);
  REQUIRE(full.size() == read.size());
  for (std::size_t k = 0; k < full.size(); ++k) {
    CAPTURE(k);
    REQUIRE(read[k].rows() == full[k].rows());
    const double scale = std::max(1.0, full[k].cwiseAbs().maxCoeff());
    CHECK((read[k] - full[k]).cwiseAbs().maxCoeff() / scale < 1e-12);
  }
}

TEST_CASE("model: every ablation setting builds, trains a step and predicts") {
  const auto base = tiny_config();
  const auto cases = synthetic_cases(base, 2);
  std::vector<Config> settings;
  for (int id = 1; id <= 8; ++id) {
    Config c = base;
    apply_ablation(c, id);
    settings.push_back(c);
  }
  for (Index tau : {1, 3, 6}) {
    Config c = base;
    c.steps_per_snapshot = tau;
    settings.push_back(c);
  }
  Config no_marginal = base;
  no_marginal.loss.marginal = 0.0;
  settings.push_back(no_marginal);
  for (const Config& c : settings) {
    INFO(to_json(c).dump());
    const SceneBatch<float> b = batch_of(c, cases);
    ad::ParameterStore<float> store;
    const Model<float> model(store, c);
    dyngraph::optim::Adam<float> adam({.lr = 1e-3});
    const double loss = train_step(model, store, adam, b);
    CHECK(std::isfinite(loss));
    Index with_grad = 0;
    for (const auto& p : store) with_grad += p.has_grad() && p.grad.norm() > 0 ? 1 : 0;
    CHECK(with_grad > store.size() / 2);
    Predictor predictor(c);
    const fc::Prediction p = predictor.predict(cases[0]);
    CHECK_NOTHROW(p.validate(&cases[0]));
    CHECK(p.num_modes == c.modes);
  }
}

TEST_CASE("model: predictions do not depend on the order of the agents in the input") {
  const Config c = tiny_config();
  const auto cases = synthetic_cases(c, 1);
  fc::Scenario reversed = cases[0];
  std::reverse(reversed.agents.begin(), reversed.agents.end());
  const Predictor model(c);
  const fc::Prediction p = model.predict(cases[0]), q = model.predict(reversed);
  REQUIRE(p.num_agents() == q.num_agents());
  for (Index n = 0; n < p.num_agents(); ++n) {
    const std::string& id = cases[0].agents[static_cast<std::size_t>(p.agents[static_cast<std::size_t>(n)])].id;
    Index m = -1;
    for (Index j = 0; j < q.num_agents(); ++j)
      if (reversed.agents[static_cast<std::size_t>(q.agents[static_cast<std::size_t>(j)])].id == id) m = j;
    REQUIRE(m >= 0);
    for (Index k = 0; k < c.modes; ++k) CHECK((p.trajectory(k, n) - q.trajectory(k, m)).cwiseAbs().maxCoeff() < 1e-4);
  }
  CHECK((p.probabilities - q.probabilities).cwiseAbs().maxCoeff() < 1e-5);
}

TEST_CASE("model: one target, pedestrians, missing observed steps, no lane nearby, no map") {
  const Config c = tiny_config();
  const Predictor model(c);
  auto cases = synthetic_cases(c, 4);
  auto check = [&](const fc::Scenario& s) {
    const fc::Prediction p = model.predict(s);
    CHECK_NOTHROW(p.validate(&s));
    CHECK(p.positions.allFinite());
  };
  SUBCASE("one interesting agent") {
    fc::Scenario s = cases[0];
    for (auto& a : s.agents) a.roles.to_predict = false;
    s.agents.front().roles.to_predict = true;
    CHECK(model.predict(s).num_agents() == 1);
    check(s);
  }
  SUBCASE("pedestrians without a box") {
    fc::Scenario s = cases[1];
    for (std::size_t i = 0; i < s.agents.size(); i += 2) {
      s.agents[i].type = fc::AgentType::Pedestrian;
      for (auto& st : s.agents[i].states) st.yaw = st.length = st.width = std::nan("");
    }
    check(s);
  }
  SUBCASE("agents missing observed steps") {
    fc::Scenario s = cases[2];
    for (auto& a : s.agents)
      for (Index t = 0; t + 1 < c.observed_steps; ++t) a.valid[static_cast<std::size_t>(t)] = 0;
    check(s);
  }
  SUBCASE("an agent far from every lane, and a scenario without a map") {
    fc::Scenario s = cases[3];
    for (auto& st : s.agents.front().states) st.x += 2000.0;
    check(s);
    s.map = nullptr;
    check(s);
  }
}

TEST_CASE("model: with the last layer of every head zeroed, the forecast is the constant-velocity baseline's") {
  // The oracle is forecast::ConstantVelocityPredictor on the raw scenario (dataset frame, double). ProgD's
  // positions are float32 scene-frame values of up to ~100 m (ulp ~1e-5 m), so 1e-3 m is rounding only; a wrong
  // time step, velocity or gap is off by at least dt x 1 m/s = 0.1 m.
  Config c = tiny_config();
  fc::Scenario s = synthetic_cases(c, 1)[0];
  // Two interesting agents miss their last observed steps: constant velocity runs from their last valid one.
  for (std::size_t a = 0, hidden = 0; a < s.agents.size() && hidden < 2; ++a) {
    if (!s.agents[a].roles.to_predict) continue;
    for (Index t = c.observed_steps - 1 - static_cast<Index>(hidden); t < c.observed_steps; ++t)
      s.agents[a].valid[static_cast<std::size_t>(t)] = 0;
    ++hidden;
  }
  auto zero_heads = [&](Predictor& model) {
    std::vector<std::string> last_layers{"decoder.marginal_head.mlp.layers.1"};
    for (Index p = 0; p < c.num_snapshots(); ++p) {
      const std::string snapshot = "decoder.snapshots." + std::to_string(p);
      last_layers.push_back(snapshot + ".coarse_head.layers.1");
      last_layers.push_back(snapshot + ".joint_head.layers.2");
    }
    for (const std::string& layer : last_layers)
      for (const char* part : {".weight", ".bias"}) model.parameters().at(layer + part).value.setZero();
  };
  const fc::Prediction cv = fc::ConstantVelocityPredictor().predict(s);
  REQUIRE(cv.num_agents() >= 2);

  SUBCASE("offsets from constant velocity: every mode is the baseline") {
    c.decoder.constant_velocity_offsets = true;
    Predictor model(c);
    zero_heads(model);
    const fc::Prediction p = model.predict(s);
    REQUIRE(p.agents == cv.agents);
    for (Index k = 0; k < c.modes; ++k)
      for (Index n = 0; n < p.num_agents(); ++n)
        CHECK((p.trajectory(k, n) - cv.trajectory(0, n)).cwiseAbs().maxCoeff() < 1e-3);
  }
  SUBCASE("the paper's offsets: every mode stays at the last observed position") {
    c.decoder.constant_velocity_offsets = false;
    Predictor model(c);
    zero_heads(model);
    const fc::Prediction p = model.predict(s);
    REQUIRE(p.agents == cv.agents);
    for (Index n = 0; n < p.num_agents(); ++n) {
      const fc::Agent& agent = s.agents[static_cast<std::size_t>(p.agents[static_cast<std::size_t>(n)])];
      Index last = c.observed_steps - 1;
      while (!agent.is_valid(last)) --last;
      const Eigen::RowVector2d seen(agent.at(last).x, agent.at(last).y);
      for (Index k = 0; k < c.modes; ++k)
        CHECK((p.trajectory(k, n).rowwise() - seen).cwiseAbs().maxCoeff() < 1e-3);
    }
  }
}

TEST_CASE("model: the real INTERACTION and Argoverse 2 fixtures go through predict (small preset)") {
  const auto dir = dyngraph::testing::data_dir();
  {
    const auto tracks = fc::interaction::read_track_file(
        dir / "interaction/recorded_trackfiles/.TestScenarioForScripts/vehicle_tracks_000.csv");
    auto map = std::make_shared<const fc::LaneMap>(
        fc::interaction::read_lanelet2_osm(dir / "interaction/maps/.TestScenarioForScripts.osm"));
    auto cases = fc::interaction::cut_into_cases(tracks);
    REQUIRE_FALSE(cases.empty());
    const Predictor model(small_preset());
    for (std::size_t i = 0; i < std::min<std::size_t>(cases.size(), 3); ++i) {
      cases[i].map = map;
      const fc::Prediction p = model.predict(cases[i]);
      CHECK_NOTHROW(p.validate(&cases[i]));
      CHECK(p.num_modes == 6);
      CHECK(p.num_steps == 30);
    }
  }
  {
    const auto scenarios = fc::load_scenarios(dir / "av2/forecasting_scenarios", fc::DatasetFormat::av2);
    REQUIRE(scenarios.size() == 1);
    Config c = small_preset();
    c.observed_steps = 50;
    c.future_steps = 60;
    const Predictor model(c);
    const auto forecasts = model.predict_batch(scenarios);
    REQUIRE(forecasts.size() == 1);
    const fc::Prediction& p = forecasts[0].prediction;
    CHECK_NOTHROW(p.validate(&scenarios[0]));
    // One snapshot sequence per mode, each over the scenario's targets only (fully connected among them); in G_1
    // every target sits at its present position.
    REQUIRE(forecasts[0].snapshots.size() == static_cast<std::size_t>(c.modes));
    for (const auto& seq : forecasts[0].snapshots) {
      REQUIRE(seq.size() == 2 * c.num_snapshots());
      CHECK(seq[0].nodes<AgentNode>().size() == p.num_agents());
      CHECK(seq[0].edges<AgentToAgent>().num_edges() == p.num_agents() * (p.num_agents() - 1));
    }
    const auto inputs = model.scene_inputs(scenarios[0]);
    for (Index i = 0; i < p.num_agents(); ++i) {
      const Index row = inputs.targets[static_cast<std::size_t>(i)];
      CHECK((forecasts[0].snapshots[0][0].nodes<AgentNode>().coordinates().row(i) - inputs.present.row(row)).norm() <
            1e-9);
    }
  }
}
