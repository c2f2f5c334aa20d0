#pragma once
/// \file
/// `progd::Config`: every setting of the ProgD reference model in one value type, read from and written to JSON
/// (every key validated: an unknown key, a wrong type or an out-of-range value throws dyngraph::Error naming the
/// key path, e.g. `decoder.lane_radius_m`). Presets `interaction` and `av2` (the paper's sizes) and `small` (CPU).
/// The paper's ablations (Tables 4-6) are settings of the same model: `apply_ablation(config, id)` for IDs 1-8,
/// `steps_per_snapshot` (tau) and `loss.marginal` (lambda2). Units: metres, seconds, steps of the data set.

#include <cmath>
#include <cstdint>
#include <exception>
#include <optional>
#include <set>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "dyngraph/forecast/lane_graph.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/types.hpp"
#include "progd/compiled_functions.hpp"

namespace progd {

using dyngraph::Index;

/// Which graphs the decoder runs its heterogeneous layers on (ablation Table 4).
enum class DecoderGraphs {
  dynamic,       ///< G_p built from the positions predicted so far, G'_p from the coarse positions (the paper)
  static_first,  ///< G_1's edges and the t = 0 coordinates for every p (ablation 6)
  none,          ///< no graph layer: heads run on the temporal tokens (ablations 2 and 3)
};

/// Agent transformer over the observed steps (paper Sec. 3.2).
struct AgentEncoderConfig {
  Index layers = 2;
  Index heads = 8;
  Index feedforward = 512;  ///< width of the Transformer feed-forward layer
  double dropout = 0.0;     ///< dropout of the Transformer layers (training only)
};

/// Road GCN: 2 graph Transformer layers on lane nodes, max-pool into polylines, 1 layer on the polyline graph,
/// unpool, fuse (concat + linear), 1 more layer on lane nodes (4 in all, fixed by the architecture).
struct RoadGcnConfig {
  Index heads = 8;
  Index feedforward = 512;
};

/// FusionGCN: static heterogeneous graph at t = 0 (agent, lane), HeteroConv layers with residual + LayerNorm.
struct FusionConfig {
  Index layers = 3;
  double agent_radius_m = 50.0;  ///< agent->agent edges within this distance (L2) at t = 0
};

/// Decoder (paper Sec. 3.3) and its ablation switches (Tables 4-5).
struct DecoderConfig {
  Index heads = 8;               ///< temporal module's Transformer layer
  Index feedforward = 512;
  bool temporal_module = true;   ///< Conv1d -> T_f tokens + sinusoidal encoding + attention across time; off:
                                 ///< every token is h_ik (ablations 2 and 4)
  DecoderGraphs graphs = DecoderGraphs::dynamic;
  bool agent_agent = true;       ///< agent->agent edges in G_p (ablation 7 turns them off)
  bool lane_agent = true;        ///< lane->agent edges in G_p (ablation 8 turns them off)
  bool multiscale = true;        ///< coarse -> update -> refine per snapshot; off: one layer and the joint head
  std::optional<double> agent_radius_m;  ///< agent->agent only within this L2 distance (none: fully connected)
  double lane_radius_m = 15.0;   ///< lane->agent when the L1 distance to a DFS candidate is below this
  bool lane_radius_inclusive = false;  ///< false: d < eps (the paper); true: d <= eps
  /// true: every head (marginal, coarse, joint) predicts offsets from each target's constant-velocity
  /// extrapolation (present velocity, progd/constant_velocity_prior.hpp), so zero head outputs forecast constant
  /// velocity; false: offsets from the interval's start position alone (the paper, and the paper's presets
  /// interaction and av2; the small preset turns it on).
  bool constant_velocity_offsets = false;
};

/// Edge geometry fed to every message and attention layer.
struct GeometryConfig {
  bool receiver_frame = true;     ///< rotate c_j - c_i into the receiver's heading (agents: present heading,
                                  ///< lanes: their direction); false: map-frame differences
  double position_scale_m = 10.0; ///< relative positions are divided by this before the layers (graphs stay in m)
};

/// Loss weights (paper Eq. loss): L = L_joint + mid L_mid + marginal L_marg + classification L_cls.
struct LossConfig {
  double mid = 1.0;             ///< lambda1
  double marginal = 1.0;        ///< lambda2 (Table 6 studies 0, 0.2, 1, 5)
  double classification = 1.0;  ///< lambda3, mode logits (not in the paper; needed to rank modes)
};

/// Optimiser settings used by the training helpers (Adam; the paper gives no learning rate).
struct OptimizerConfig {
  double learning_rate = 5e-4;
  double weight_decay = 0.0;
  double clip_grad_norm = 5.0;  ///< global gradient-norm clip (0: none)
};

struct Config {
  std::string preset = "custom";  ///< informational: the preset this config started from
  Index hidden = 256;             ///< d, the width of every feature
  Index observed_steps = 10;      ///< T_o
  Index future_steps = 30;        ///< T_f
  Index steps_per_snapshot = 10;  ///< tau; must divide T_f (P = T_f / tau snapshots)
  Index modes = 6;                ///< K joint modes
  double dt = 0.1;                ///< seconds per step
  std::uint64_t seed = 1;         ///< weight initialisation
  AgentEncoderConfig agent_encoder;
  RoadGcnConfig road_gcn;
  FusionConfig fusion;
  DecoderConfig decoder;
  GeometryConfig geometry;
  LossConfig loss;
  OptimizerConfig optimizer;
  dyngraph::forecast::CandidateOptions candidates;  ///< DFS candidate lanes (horizon_s: T_f x dt when unset)

  Index num_snapshots() const { return future_steps / steps_per_snapshot; }  ///< P
  /// Throws dyngraph::Error naming the first invalid setting.
  void validate() const;
};

/// The paper's INTERACTION model: d = 256, 2 agent layers, K = 6, T_o = 10, T_f = 30, tau = 10.
inline Config interaction_preset() {
  Config c;
  c.preset = "interaction";
  return c;
}

/// The paper's Argoverse 2 model: 4 agent layers, T_o = 50, T_f = 60.
inline Config av2_preset() {
  Config c;
  c.preset = "av2";
  c.agent_encoder.layers = 4;
  c.observed_steps = 50;
  c.future_steps = 60;
  c.fusion.agent_radius_m = 100.0;
  return c;
}

/// A CPU-sized model with INTERACTION's horizon: d = 64, 4 heads, 2 fusion layers.
inline Config small_preset() {
  Config c;
  c.preset = "small";
  c.hidden = 64;
  c.agent_encoder = {1, 4, 128, 0.0};
  c.road_gcn = {4, 128};
  c.fusion.layers = 2;
  c.decoder.heads = 4;
  c.decoder.feedforward = 128;
  c.optimizer.learning_rate = 2e-3;  // measured on the demo's set: 7 minutes of batch 8 end 36% below constant velocity
  c.decoder.constant_velocity_offsets = true;  // a short CPU run cannot learn the extrapolation (docs/progd.md)
  return c;
}

/// The preset called `name` (interaction, av2, small); throws dyngraph::Error listing the names otherwise.
inline Config preset(std::string_view name) {
  if (name == "interaction") return interaction_preset();
  if (name == "av2") return av2_preset();
  if (name == "small") return small_preset();
  throw dyngraph::Error("unknown ProgD preset '" + std::string(name) + "' (expected interaction, av2 or small)");
}

/// Applies row `id` of the paper's Table 4 (ablation of the decoder) to the decoder settings:
///   1 full model; 2 no temporal module, no graphs, no multiscale; 3 temporal module, no graphs; 4 dynamic graphs
///   without temporal module and without multiscale; 5 dynamic graphs without multiscale; 6 static graphs (G_1);
///   7 dynamic lane->agent only; 8 dynamic agent->agent only (6-8 without multiscale).
/// Throws dyngraph::Error for an id outside 1..8.
inline void apply_ablation(Config& c, int id) {
  DecoderConfig& d = c.decoder;
  d.temporal_module = true;
  d.graphs = DecoderGraphs::dynamic;
  d.agent_agent = d.lane_agent = true;
  d.multiscale = id == 1;
  switch (id) {
    case 1: case 5: break;
    case 2: d.temporal_module = false; d.graphs = DecoderGraphs::none; break;
    case 3: d.graphs = DecoderGraphs::none; break;
    case 4: d.temporal_module = false; break;
    case 6: d.graphs = DecoderGraphs::static_first; break;
    case 7: d.agent_agent = false; break;
    case 8: d.lane_agent = false; break;
    default: throw dyngraph::Error("ablation id must be 1..8, got " + std::to_string(id));
  }
}

namespace detail {

[[noreturn]] inline void config_error(const std::string& key, const std::string& problem) {
  throw dyngraph::Error("ProgD config: '" + key + "' " + problem);
}

/// Reads the keys of one JSON object into fields, rejecting unknown keys and wrong types.
class ObjectReader {
public:
  ObjectReader(const nlohmann::json& j, std::string path) : j_(j), path_(std::move(path)) {
    if (!j.is_object()) config_error(path_.empty() ? "<root>" : path_, "must be a JSON object");
  }
  ~ObjectReader() noexcept(false) {
    if (std::uncaught_exceptions() > 0) return;
    for (const auto& [key, value] : j_.items())
      if (seen_.count(key) == 0) config_error(key_path(key), "is not a known setting");
  }
  ObjectReader(const ObjectReader&) = delete;
  ObjectReader& operator=(const ObjectReader&) = delete;

  std::string key_path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  const nlohmann::json* find(const std::string& key) {
    seen_.insert(key);
    auto it = j_.find(key);
    return it == j_.end() ? nullptr : &*it;
  }
  void read(const std::string& key, Index& v, Index min_value) {
    if (const auto* x = find(key)) {
      if (!x->is_number_integer()) config_error(key_path(key), "must be an integer");
      const auto value = x->get<std::int64_t>();
      if (value < min_value) config_error(key_path(key), "must be >= " + std::to_string(min_value));
      v = value;
    }
  }
  void read(const std::string& key, std::uint64_t& v) {
    if (const auto* x = find(key)) {
      if (!x->is_number_unsigned()) config_error(key_path(key), "must be a non-negative integer");
      v = x->get<std::uint64_t>();
    }
  }
  void read(const std::string& key, double& v) {
    if (const auto* x = find(key)) {
      if (!x->is_number()) config_error(key_path(key), "must be a number");
      v = x->get<double>();
    }
  }
  void read(const std::string& key, bool& v) {
    if (const auto* x = find(key)) {
      if (!x->is_boolean()) config_error(key_path(key), "must be true or false");
      v = x->get<bool>();
    }
  }
  void read(const std::string& key, std::string& v) {
    if (const auto* x = find(key)) {
      if (!x->is_string()) config_error(key_path(key), "must be a string");
      v = x->get<std::string>();
    }
  }
  /// A number or null (null clears the optional).
  void read(const std::string& key, std::optional<double>& v) {
    if (const auto* x = find(key)) {
      if (x->is_null()) v.reset();
      else if (x->is_number()) v = x->get<double>();
      else config_error(key_path(key), "must be a number or null");
    }
  }
  template <class F>
  void object(const std::string& key, F&& f) {
    if (const auto* x = find(key)) {
      ObjectReader sub(*x, key_path(key));
      f(sub);
    }
  }

private:
  const nlohmann::json& j_;
  std::string path_;
  std::set<std::string> seen_;
};

inline const char* graphs_name(DecoderGraphs g) {
  switch (g) {
    case DecoderGraphs::dynamic: return "dynamic";
    case DecoderGraphs::static_first: return "static";
    case DecoderGraphs::none: return "none";
  }
  return "dynamic";
}

inline void check_positive(const std::string& key, double v) {
  if (!(v > 0) || !std::isfinite(v)) config_error(key, "must be a finite number > 0, got " + std::to_string(v));
}
inline void check_non_negative(const std::string& key, double v) {
  if (!(v >= 0) || !std::isfinite(v)) config_error(key, "must be a finite number >= 0, got " + std::to_string(v));
}

}  // namespace detail

#if PROGD_FUNCTION_BODIES
PROGD_DECL void Config::validate() const {
  using detail::config_error;
  if (hidden < 1) config_error("hidden", "must be >= 1");
  if (observed_steps < 1) config_error("observed_steps", "must be >= 1");
  if (future_steps < 1) config_error("future_steps", "must be >= 1");
  if (steps_per_snapshot < 1 || future_steps % steps_per_snapshot != 0)
    config_error("steps_per_snapshot", "must divide future_steps (" + std::to_string(future_steps) + "), got " +
                                           std::to_string(steps_per_snapshot));
  if (modes < 1) config_error("modes", "must be >= 1");
  detail::check_positive("dt", dt);
  if (agent_encoder.layers < 1) config_error("agent_encoder.layers", "must be >= 1");
  if (agent_encoder.heads < 1 || hidden % agent_encoder.heads != 0)
    config_error("agent_encoder.heads", "must divide hidden (" + std::to_string(hidden) + ")");
  if (road_gcn.heads < 1 || hidden % road_gcn.heads != 0)
    config_error("road_gcn.heads", "must divide hidden (" + std::to_string(hidden) + ")");
  if (decoder.heads < 1 || hidden % decoder.heads != 0)
    config_error("decoder.heads", "must divide hidden (" + std::to_string(hidden) + ")");
  if (agent_encoder.feedforward < 1) config_error("agent_encoder.feedforward", "must be >= 1");
  if (road_gcn.feedforward < 1) config_error("road_gcn.feedforward", "must be >= 1");
  if (decoder.feedforward < 1) config_error("decoder.feedforward", "must be >= 1");
  if (!(agent_encoder.dropout >= 0 && agent_encoder.dropout < 1))
    config_error("agent_encoder.dropout", "must be in [0, 1)");
  if (fusion.layers < 1) config_error("fusion.layers", "must be >= 1");
  detail::check_non_negative("fusion.agent_radius_m", fusion.agent_radius_m);
  if (decoder.agent_radius_m) detail::check_non_negative("decoder.agent_radius_m", *decoder.agent_radius_m);
  detail::check_non_negative("decoder.lane_radius_m", decoder.lane_radius_m);
  if (decoder.graphs == DecoderGraphs::none && decoder.multiscale)
    config_error("decoder.multiscale", "needs decoder graphs (coarse -> update -> refine runs on G_p and G'_p)");
  if (decoder.graphs != DecoderGraphs::none && !decoder.agent_agent && !decoder.lane_agent)
    config_error("decoder.agent_agent", "and decoder.lane_agent are both off: use decoder.graphs = \"none\"");
  detail::check_positive("geometry.position_scale_m", geometry.position_scale_m);
  detail::check_non_negative("loss.mid", loss.mid);
  detail::check_non_negative("loss.marginal", loss.marginal);
  detail::check_non_negative("loss.classification", loss.classification);
  detail::check_positive("optimizer.learning_rate", optimizer.learning_rate);
  detail::check_non_negative("optimizer.weight_decay", optimizer.weight_decay);
  detail::check_non_negative("optimizer.clip_grad_norm", optimizer.clip_grad_norm);
  detail::check_non_negative("candidates.start_radius_m", candidates.start_radius);
  detail::check_non_negative("candidates.margin_m", candidates.margin);
  detail::check_non_negative("candidates.max_path_length_m", candidates.max_path_length);
  detail::check_non_negative("candidates.pedestrian_radius_m", candidates.pedestrian_radius);
}
#endif

/// Reads a config: `preset` (default "interaction") gives the starting values, then `ablation` (1..8, optional)
/// is applied, then every other key overrides. Throws dyngraph::Error naming the key on any problem, and
/// validates the result.
PROGD_DECL Config config_from_json(const nlohmann::json& j)
#if PROGD_FUNCTION_BODIES
{
  Config c;
  {
    detail::ObjectReader root(j, "");
    std::string preset_name = "interaction";
    root.read("preset", preset_name);
    c = preset(preset_name);
    Index ablation = 0;
    root.read("ablation", ablation, 1);
    if (ablation > 8) detail::config_error("ablation", "must be 1..8");
    if (ablation > 0) apply_ablation(c, static_cast<int>(ablation));
    root.read("hidden", c.hidden, 1);
    root.read("observed_steps", c.observed_steps, 1);
    root.read("future_steps", c.future_steps, 1);
    root.read("steps_per_snapshot", c.steps_per_snapshot, 1);
    root.read("modes", c.modes, 1);
    root.read("dt", c.dt);
    root.read("seed", c.seed);
    root.object("agent_encoder", [&](detail::ObjectReader& r) {
      r.read("layers", c.agent_encoder.layers, 1);
      r.read("heads", c.agent_encoder.heads, 1);
      r.read("feedforward", c.agent_encoder.feedforward, 1);
      r.read("dropout", c.agent_encoder.dropout);
    });
    root.object("road_gcn", [&](detail::ObjectReader& r) {
      r.read("heads", c.road_gcn.heads, 1);
      r.read("feedforward", c.road_gcn.feedforward, 1);
    });
    root.object("fusion", [&](detail::ObjectReader& r) {
      r.read("layers", c.fusion.layers, 1);
      r.read("agent_radius_m", c.fusion.agent_radius_m);
    });
    root.object("decoder", [&](detail::ObjectReader& r) {
      r.read("heads", c.decoder.heads, 1);
      r.read("feedforward", c.decoder.feedforward, 1);
      r.read("temporal_module", c.decoder.temporal_module);
      std::string graphs = detail::graphs_name(c.decoder.graphs);
      r.read("graphs", graphs);
      if (graphs == "dynamic") c.decoder.graphs = DecoderGraphs::dynamic;
      else if (graphs == "static") c.decoder.graphs = DecoderGraphs::static_first;
      else if (graphs == "none") c.decoder.graphs = DecoderGraphs::none;
      else detail::config_error("decoder.graphs", "must be \"dynamic\", \"static\" or \"none\", got \"" + graphs + "\"");
      r.read("agent_agent", c.decoder.agent_agent);
      r.read("lane_agent", c.decoder.lane_agent);
      r.read("multiscale", c.decoder.multiscale);
      r.read("agent_radius_m", c.decoder.agent_radius_m);
      r.read("lane_radius_m", c.decoder.lane_radius_m);
      r.read("lane_radius_inclusive", c.decoder.lane_radius_inclusive);
      r.read("constant_velocity_offsets", c.decoder.constant_velocity_offsets);
    });
    root.object("geometry", [&](detail::ObjectReader& r) {
      r.read("receiver_frame", c.geometry.receiver_frame);
      r.read("position_scale_m", c.geometry.position_scale_m);
    });
    root.object("loss", [&](detail::ObjectReader& r) {
      r.read("mid", c.loss.mid);
      r.read("marginal", c.loss.marginal);
      r.read("classification", c.loss.classification);
    });
    root.object("optimizer", [&](detail::ObjectReader& r) {
      r.read("learning_rate", c.optimizer.learning_rate);
      r.read("weight_decay", c.optimizer.weight_decay);
      r.read("clip_grad_norm", c.optimizer.clip_grad_norm);
    });
    root.object("candidates", [&](detail::ObjectReader& r) {
      r.read("start_radius_m", c.candidates.start_radius);
      r.read("max_heading_difference_rad", c.candidates.max_heading_difference);
      r.read("horizon_s", c.candidates.horizon_s);
      r.read("margin_m", c.candidates.margin);
      r.read("max_path_length_m", c.candidates.max_path_length);
      r.read("lane_change_cost_m", c.candidates.lane_change_cost);
      r.read("pedestrian_radius_m", c.candidates.pedestrian_radius);
    });
  }
  c.validate();
  return c;
}
#else
;
#endif

/// Parses JSON text (see config_from_json); a syntax error names `source` and the byte offset.
PROGD_DECL Config config_from_json_text(std::string_view text, const std::string& source = "<config>")
#if PROGD_FUNCTION_BODIES
{
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw dyngraph::InputError(source, dyngraph::InputError::Location::at_byte(e.byte), "json", "is not valid JSON");
  }
  return config_from_json(j);
}
#else
;
#endif

/// Every setting as JSON (config_from_json(to_json(c)) == c, the ablation expanded into its settings).
PROGD_DECL nlohmann::json to_json(const Config& c)
#if PROGD_FUNCTION_BODIES
{
  nlohmann::json j;
  j["preset"] = c.preset == "custom" ? "interaction" : c.preset;
  j["hidden"] = c.hidden;
  j["observed_steps"] = c.observed_steps;
  j["future_steps"] = c.future_steps;
  j["steps_per_snapshot"] = c.steps_per_snapshot;
  j["modes"] = c.modes;
  j["dt"] = c.dt;
  j["seed"] = c.seed;
  j["agent_encoder"] = {{"layers", c.agent_encoder.layers}, {"heads", c.agent_encoder.heads},
                        {"feedforward", c.agent_encoder.feedforward}, {"dropout", c.agent_encoder.dropout}};
  j["road_gcn"] = {{"heads", c.road_gcn.heads}, {"feedforward", c.road_gcn.feedforward}};
  j["fusion"] = {{"layers", c.fusion.layers}, {"agent_radius_m", c.fusion.agent_radius_m}};
  j["decoder"] = {{"heads", c.decoder.heads},
                  {"feedforward", c.decoder.feedforward},
                  {"temporal_module", c.decoder.temporal_module},
                  {"graphs", detail::graphs_name(c.decoder.graphs)},
                  {"agent_agent", c.decoder.agent_agent},
                  {"lane_agent", c.decoder.lane_agent},
                  {"multiscale", c.decoder.multiscale},
                  {"agent_radius_m", c.decoder.agent_radius_m ? nlohmann::json(*c.decoder.agent_radius_m) : nlohmann::json()},
                  {"lane_radius_m", c.decoder.lane_radius_m},
                  {"lane_radius_inclusive", c.decoder.lane_radius_inclusive},
                  {"constant_velocity_offsets", c.decoder.constant_velocity_offsets}};
  j["geometry"] = {{"receiver_frame", c.geometry.receiver_frame}, {"position_scale_m", c.geometry.position_scale_m}};
  j["loss"] = {{"mid", c.loss.mid}, {"marginal", c.loss.marginal}, {"classification", c.loss.classification}};
  j["optimizer"] = {{"learning_rate", c.optimizer.learning_rate},
                    {"weight_decay", c.optimizer.weight_decay},
                    {"clip_grad_norm", c.optimizer.clip_grad_norm}};
  const auto& q = c.candidates;
  j["candidates"] = {{"start_radius_m", q.start_radius},
                     {"max_heading_difference_rad", q.max_heading_difference},
                     {"horizon_s", q.horizon_s ? nlohmann::json(*q.horizon_s) : nlohmann::json()},
                     {"margin_m", q.margin},
                     {"max_path_length_m", q.max_path_length},
                     {"lane_change_cost_m", q.lane_change_cost ? nlohmann::json(*q.lane_change_cost) : nlohmann::json()},
                     {"pedestrian_radius_m", q.pedestrian_radius}};
  return j;
}
#else
;
#endif

}  // namespace progd
