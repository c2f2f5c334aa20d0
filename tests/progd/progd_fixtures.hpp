#pragma once
// Shared by the ProgD suites: tiny configurations and synthetic scenarios to run the model on.
#include <memory>
#include <vector>

#include "dyngraph/forecast/synthetic.hpp"
#include "progd/progd.hpp"

namespace progd::testing {

/// A model small enough for finite differences: d = 8, 2 heads, K = 3, T_o = 4, T_f = 6, tau = 2 (P = 3).
inline Config tiny_config() {
  Config c = small_preset();
  c.preset = "tiny";
  c.hidden = 8;
  c.agent_encoder = {1, 2, 16, 0.0};
  c.road_gcn = {2, 16};
  c.fusion.layers = 1;
  c.decoder.heads = 2;
  c.decoder.feedforward = 16;
  c.modes = 3;
  c.observed_steps = 4;
  c.future_steps = 6;
  c.steps_per_snapshot = 2;
  return c;
}

/// `count` synthetic cases of one map kind with the config's time split (map attached, ground truth included).
inline std::vector<dyngraph::forecast::Scenario> synthetic_cases(const Config& c, Index count,
                                                                 dyngraph::forecast::synthetic::MapKind kind =
                                                                     dyngraph::forecast::synthetic::MapKind::Intersection,
                                                                 std::uint64_t seed = 3) {
  namespace syn = dyngraph::forecast::synthetic;
  const syn::RoadNetwork net = syn::make_map(kind);
  auto map = std::make_shared<const dyngraph::forecast::LaneMap>(net.map);
  syn::CaseOptions options = syn::default_case_options(kind);
  options.split = {c.observed_steps, c.future_steps, c.dt};
  options.warmup_steps = 200;
  return syn::generate_cases(net, map, seed, count, options);
}

/// The scene inputs of `cases` for a model with config `c` (one lane-graph cache for all).
inline std::vector<dyngraph::forecast::SceneInputs> scene_inputs(const Config& c,
                                                                 const std::vector<dyngraph::forecast::Scenario>& cases) {
  dyngraph::forecast::LaneGraphCache cache;
  std::vector<dyngraph::forecast::SceneInputs> out;
  for (const auto& s : cases)
    out.push_back(dyngraph::forecast::make_scene_inputs(s, cache, {c.observed_steps, c.future_steps, c.candidates}));
  return out;
}

template <class Scalar = float>
SceneBatch<Scalar> batch_of(const Config& c, const std::vector<dyngraph::forecast::Scenario>& cases) {
  return make_scene_batch<Scalar>(scene_inputs(c, cases), c);
}

}  // namespace progd::testing
