#pragma once
/// \file
/// `progd::Predictor`: a trained ProgD model behind the library's forecast::Predictor interface, so every tool
/// that takes a predictor (progd predict, metrics, plots) runs ProgD. `predict_batch` forecasts many scenarios in
/// one pass; each result holds the K joint modes in the dataset's own frame (positions and yaw of every target at
/// every future step, modes sorted by probability, most likely first) and each mode's decoder snapshots G_p / G'_p
/// (scene-frame coordinates; agent rows are the scenario's targets in Prediction::agents order).
///
/// Only observed steps are read. The model (and its ParameterStore) is owned; lane graphs are cached per map.
/// Thread safety: predict and predict_batch may be called from several threads at once.

#include <algorithm>
#include <memory>
#include <mutex>
#include <numeric>
#include <string>
#include <vector>

#include "dyngraph/forecast/baselines/predictor.hpp"
#include "dyngraph/io/checkpoint.hpp"
#include "progd/compiled_functions.hpp"
#include "progd/model.hpp"

namespace progd {

/// One scenario's forecast.
struct Forecast {
  dyngraph::forecast::Prediction prediction;
  /// Per mode (in the prediction's order, most likely first): G_1, G'_1, ... of this scenario, scene frame; agent
  /// row i is target i. Empty when snapshots were not recorded or the decoder has no graphs.
  std::vector<dyngraph::SnapshotSequence<DecoderSchema, float>> snapshots;
};

class Predictor : public dyngraph::forecast::Predictor {
public:
  /// A model with freshly initialised weights (Config::seed).
  explicit Predictor(const Config& config) : store_(std::make_unique<ad::ParameterStore<float>>()),
                                             model_(std::make_unique<Model<float>>(*store_, config)) {}

  /// A model whose weights are loaded from a safetensors checkpoint written by dyngraph::io::save_checkpoint
  /// (parameter names as in docs/progd.md). Throws dyngraph::InputError naming the file on a mismatch.
  Predictor(const Config& config, const std::filesystem::path& checkpoint) : Predictor(config) {
    dyngraph::io::load_checkpoint<float>(checkpoint, *store_, nullptr);
  }

  std::string name() const override { return "progd"; }
  const Config& config() const noexcept { return model_->config(); }
  const Model<float>& model() const noexcept { return *model_; }
  ad::ParameterStore<float>& parameters() noexcept { return *store_; }

  /// The K joint modes of `default_prediction_targets(scenario)` (see the file comment).
  dyngraph::forecast::Prediction predict(const dyngraph::forecast::Scenario& scenario) const override {
    return std::move(predict_batch({&scenario, 1}, false).front().prediction);
  }

  /// Forecasts of several scenarios in one pass (`with_snapshots`: also record the decoder graphs).
  std::vector<Forecast> predict_batch(std::span<const dyngraph::forecast::Scenario> scenarios,
                                      bool with_snapshots = true) const {
    std::vector<dyngraph::forecast::SceneInputs> scenes;
    for (const auto& s : scenarios) scenes.push_back(scene_inputs(s));
    return predict_scenes(std::move(scenes), with_snapshots);
  }

  /// Forecasts of scenes already turned into model inputs (scene_inputs; e.g. a training run's cached ones).
  std::vector<Forecast> predict_scenes(std::vector<dyngraph::forecast::SceneInputs> scenes, bool with_snapshots = false) const;

  /// The model inputs of one scenario (scene frame, lane graph from the per-map cache, DFS candidates).
  dyngraph::forecast::SceneInputs scene_inputs(const dyngraph::forecast::Scenario& s) const {
    dyngraph::forecast::SceneInputOptions options{config().observed_steps, config().future_steps, config().candidates};
    return dyngraph::forecast::make_scene_inputs(s, lane_graphs_, options);
  }

private:
  std::vector<Forecast> split_forecasts(const SceneBatch<float>& b, const DecoderOutputs<float>& out) const;

  // The part of every recorded snapshot that belongs to scenario s in one mode: its (s, mode) agent rows and the
  // scenario's lanes.
  static dyngraph::SnapshotSequence<DecoderSchema, float> mode_snapshots(
      const SceneBatch<float>& b, const dyngraph::SnapshotSequence<DecoderSchema, float>& all, Index s, Index mode);

  std::unique_ptr<ad::ParameterStore<float>> store_;
  std::unique_ptr<Model<float>> model_;
  mutable dyngraph::forecast::LaneGraphCache lane_graphs_;
};

// The long members: compiled once with dyngraph::progd_compiled (see progd/compiled_functions.hpp).
#if PROGD_FUNCTION_BODIES
PROGD_DECL std::vector<Forecast> Predictor::predict_scenes(std::vector<dyngraph::forecast::SceneInputs> scenes,
                                                           bool with_snapshots) const {
  const SceneBatch<float> batch = make_scene_batch<float>(std::move(scenes), config());
  ad::Tape<float> tape;
  ad::NoGradGuard<float> no_grad(tape);
  const DecoderOutputs<float> out = model_->forward(tape, batch, {.record_snapshots = with_snapshots});
  return split_forecasts(batch, out);
}
#endif

#if PROGD_FUNCTION_BODIES
PROGD_DECL std::vector<Forecast> Predictor::split_forecasts(const SceneBatch<float>& b, const DecoderOutputs<float>& out) const {
  const Index K = config().modes, Tf = config().future_steps;
  const RowMatrix<float>& joint = out.joint.value();
  const RowMatrix<float>& logits = out.logits.value();
  std::vector<Forecast> result;
  for (Index s = 0; s < b.num_scenarios(); ++s) {
    const Index n = b.target_offsets[static_cast<std::size_t>(s) + 1] - b.target_offsets[static_cast<std::size_t>(s)];
    // Mode probabilities: softmax of the logits; modes reordered most likely first.
    Eigen::VectorXd p = logits.row(s).transpose().cast<double>();
    p = (p.array() - p.maxCoeff()).exp();
    p /= p.sum();
    std::vector<Index> order(static_cast<std::size_t>(K));
    std::iota(order.begin(), order.end(), Index{0});
    std::stable_sort(order.begin(), order.end(), [&](Index a, Index c) { return p[a] > p[c]; });
    Coordinates positions(K * n * Tf, 2);
    Eigen::VectorXd probabilities(K);
    for (Index k = 0; k < K; ++k) {
      const Index mode = order[static_cast<std::size_t>(k)];
      probabilities[k] = p[mode];
      for (Index i = 0; i < n; ++i) {
        const Index row = b.replication.row(s, mode, i);
        for (Index t = 0; t < Tf; ++t) {
          positions((k * n + i) * Tf + t, 0) = joint(row, 2 * t);
          positions((k * n + i) * Tf + t, 1) = joint(row, 2 * t + 1);
        }
      }
    }
    Forecast f;
    f.prediction = dyngraph::forecast::to_prediction(b.scenes[static_cast<std::size_t>(s)], positions, probabilities);
    if (!out.snapshots.empty())
      for (Index mode : order) f.snapshots.push_back(mode_snapshots(b, out.snapshots, s, mode));
    result.push_back(std::move(f));
  }
  return result;
}
#endif

#if PROGD_FUNCTION_BODIES
PROGD_DECL dyngraph::SnapshotSequence<DecoderSchema, float> Predictor::mode_snapshots(
    const SceneBatch<float>& b, const dyngraph::SnapshotSequence<DecoderSchema, float>& all, Index s, Index mode) {
  dyngraph::SnapshotSequence<DecoderSchema, float> out;
  const Index a0 = b.replication.row(s, mode, 0);
  const Index na = b.replication.num_agents(s);
  const Index l0 = b.lane_offsets[static_cast<std::size_t>(s)];
  const Index nl = b.lane_offsets[static_cast<std::size_t>(s) + 1] - l0;
  for (const auto& snap : all) {
    DecoderGraph<float> g;
    const auto& agents = snap.template nodes<AgentNode>();
    const auto& lanes = snap.template nodes<LaneNode>();
    g.template set_nodes<AgentNode>(dyngraph::NodeStore<float>::with_coordinates(agents.coordinates().middleRows(a0, na)));
    g.template set_nodes<LaneNode>(dyngraph::NodeStore<float>::with_coordinates(lanes.coordinates().middleRows(l0, nl)));
    auto restrict = [&](const dyngraph::RelationStore<float>& e, Index s0, Index ns) {
      std::vector<Index> src, dst;
      for (Index k = 0; k < e.num_edges(); ++k) {
        const Index d = e.dst()[static_cast<std::size_t>(k)], from = e.src()[static_cast<std::size_t>(k)];
        if (d < a0 || d >= a0 + na) continue;
        src.push_back(from - s0);
        dst.push_back(d - a0);
      }
      return dyngraph::RelationStore<float>::from_edges(ns, na, src, dst);
    };
    g.template set_edges<AgentToAgent>(restrict(snap.template edges<AgentToAgent>(), a0, na));
    g.template set_edges<LaneToAgent>(restrict(snap.template edges<LaneToAgent>(), l0, nl));
    out.push_back(std::move(g), snap.interval());
  }
  return out;
}
#endif

}  // namespace progd
