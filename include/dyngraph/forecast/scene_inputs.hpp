#pragma once
/// \file
/// The tensors a scene-centric model (ProgD) consumes for one Scenario, in its scene frame: per-agent step
/// features with a padding mask, present positions and headings, the lane graph of the map with lane features
/// and per-agent DFS candidate lane nodes, and the ground-truth future. to_prediction() maps a model's output
/// back to a Prediction in the dataset frame. Units: metres, metres per second, seconds. Pure functions over
/// value types (thread-safe); LaneGraphCache locks itself.
///
/// Model rows are the agents with at least one valid step in the observed window, in scenario order; row i is
/// scenario agent SceneInputs::agents[i] (not agent i when an earlier agent is unobserved).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "dyngraph/autodiff/mask.hpp"
#include "dyngraph/bgl/road_graph.hpp"
#include "dyngraph/edges/candidate_lists.hpp"
#include "dyngraph/forecast/baselines/predictor.hpp"
#include "dyngraph/forecast/lane_graph.hpp"
#include "dyngraph/forecast/lane_map.hpp"
#include "dyngraph/forecast/metrics/yaw_from_positions.hpp"
#include "dyngraph/forecast/prediction.hpp"
#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/forecast/scene_frame.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph::forecast {

/// The four agent classes of the type one-hot: Vehicle = is_vehicle (Car, Vehicle, Bus, Motorcyclist);
/// Pedestrian = Pedestrian, PedestrianOrBicycle (INTERACTION's pedestrian/bicycle); Cyclist = Cyclist,
/// RiderlessBicycle; Other = Static, Background, Construction, Unknown.
enum class AgentClass : std::uint8_t { Vehicle = 0, Pedestrian = 1, Cyclist = 2, Other = 3 };
inline constexpr Index kAgentClassCount = 4;

inline AgentClass agent_class(AgentType t) {
  if (is_vehicle(t)) return AgentClass::Vehicle;
  if (t == AgentType::Pedestrian || t == AgentType::PedestrianOrBicycle) return AgentClass::Pedestrian;
  if (t == AgentType::Cyclist || t == AgentType::RiderlessBicycle) return AgentClass::Cyclist;
  return AgentClass::Other;
}

/// Columns of SceneInputs::history, scene frame:
///  0, 1   dx, dy: displacement (m) from the agent's previous valid step in the window; 0 at its first one
///  2, 3   vx, vy: velocity (m/s)
///  4, 5   cos yaw, sin yaw: the yaw where finite, else agent_heading (direction of motion; pedestrians)
///  6, 7   length, width (m); 0 where the dataset has none (NaN: INTERACTION pedestrians/bicycles, all of AV2)
///  8..11  agent class one-hot (agent_class): vehicle, pedestrian, cyclist, other
///  12     valid: 1 (a missing step is an all-zero row, true in history_padding)
inline constexpr Index kAgentStepFeatureCount = 13;

/// What make_scene_inputs takes from a scenario.
struct SceneInputOptions {
  Index observed_steps = 0;     ///< T_o: the last T_o observed steps, ending at the present; 0 = all of the split's
  Index future_steps = 0;       ///< T_f: the first T_f future steps; 0 = all of the split's
  CandidateOptions candidates;  ///< DFS candidates; an unset horizon_s becomes T_f x dt
};

/// One scenario as model input (see the file comment). N model rows, T_o = split.observed_steps,
/// T_f = split.future_steps, N_l lane nodes. Value type.
struct SceneInputs {
  std::string scenario_id;
  SceneFrame frame;              ///< dataset frame -> scene frame (frame.inverse() maps back)
  TimeSplit split;               ///< T_o + T_f steps at the scenario's dt; split.present_step() is window step T_o - 1
  std::vector<Index> agents;     ///< N: scenario agent index of each model row (ascending)
  std::vector<Index> targets;    ///< model rows of the agents to predict (default_prediction_targets, ascending)
  std::vector<AgentType> types;  ///< N
  RowMatrix<float> history;      ///< (N * T_o) x kAgentStepFeatureCount; row i*T_o + s = row i at window step s
  ad::Mask history_padding;      ///< N x T_o, true = step missing (its history row is 0)
  Coordinates present;           ///< N x 2, position at the row's last valid observed step (t = 0 for most), m
  Coordinates heading;           ///< N x 2, (cos, sin) of agent_heading at that step
  RowMatrix<float> speed;        ///< N x 1, |velocity| at that step, m/s
  LaneGraph lanes;               ///< lane graph of the map in the scene frame (zero nodes without a map)
  RowMatrix<float> lane_features;  ///< N_l x kLaneNodeFeatureCount (lane_node_features of `lanes`)
  CandidateLists candidates;     ///< N lists, one per model row: lane node indices (lane_candidates), ascending
  Coordinates future;            ///< (N * T_f) x 2, row i*T_f + t = row i at future step t; 0 where invalid
  ad::Mask future_valid;         ///< N x T_f, true = ground truth present
  /// False when no row has a valid future step (test data): then `future` and `future_valid` have no rows.
  bool has_future() const { return future_valid.rows() > 0; }
};

/// The scene frame of a scenario: av2_scene_frame if it has an ego (roles.is_ego) and a focal track
/// (TrackCategory::Focal; only the AV2 reader sets it), else interaction_scene_frame (INTERACTION test files
/// mark an ego too, but no focal track). Throws dyngraph::Error as those do.
inline SceneFrame scene_frame_for(const Scenario& sc) {
  bool ego = false, focal = false;
  for (const Agent& a : sc.agents) {
    ego = ego || a.roles.is_ego;
    focal = focal || a.roles.category == TrackCategory::Focal;
  }
  return ego && focal ? av2_scene_frame(sc) : interaction_scene_frame(sc);
}

/// Lane graphs and road graphs built once per LaneMap, keyed by the map's address. Each entry holds a
/// reference to its map, so the address is not reused while the cache lives. Thread-safe: get() may be called
/// from many threads (a map first seen by two threads at once may be built twice; one result is kept).
class LaneGraphCache {
public:
  /// The lane graph (dataset frame) and its road graph (frame independent).
  struct Entry {
    LaneGraph graph;
    bgl::RoadGraph road;
  };

  explicit LaneGraphCache(LaneGraphOptions options = {}) : options_(options) {}

  /// The entry of `map`, built on first use; a null map gives the entry of an empty map (zero nodes). Throws as
  /// build_lane_graph does. The entry stays valid while the returned pointer lives.
  std::shared_ptr<const Entry> get(const std::shared_ptr<const LaneMap>& map) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (auto it = entries_.find(map.get()); it != entries_.end()) return it->second.entry;
    }
    LaneGraph graph = build_lane_graph(map ? *map : LaneMap{}, options_);
    bgl::RoadGraph road = to_road_graph(graph);
    auto entry = std::make_shared<const Entry>(Entry{std::move(graph), std::move(road)});
    std::lock_guard<std::mutex> lock(mutex_);
    return entries_.try_emplace(map.get(), Slot{map, std::move(entry)}).first->second.entry;
  }

  /// Number of maps built so far (the null map counts once).
  Index size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return static_cast<Index>(entries_.size());
  }

private:
  struct Slot {
    std::shared_ptr<const LaneMap> map;  // keeps the key's address alive
    std::shared_ptr<const Entry> entry;
  };
  LaneGraphOptions options_;
  mutable std::mutex mutex_;
  std::unordered_map<const LaneMap*, Slot> entries_;
};

namespace detail {

[[noreturn]] inline void scene_input_error(const Scenario& sc, std::string field, std::string problem) {
  throw InputError("scenario '" + sc.id + "' (" + sc.location + ")", InputError::Location::none(), std::move(field),
                   std::move(problem));
}

/// Throws InputError unless the state of a valid step is usable: finite position and velocity, yaw, length
/// and width finite or NaN (NaN means "not given").
inline void check_model_state(const Scenario& sc, const Agent& a, Index step) {
  const AgentState& s = a.at(step);
  const std::pair<const char*, double> required[] = {{"x", s.x}, {"y", s.y}, {"vx", s.vx}, {"vy", s.vy}};
  const std::pair<const char*, double> optional[] = {{"yaw", s.yaw}, {"length", s.length}, {"width", s.width}};
  auto fail = [&](const char* field, double v, const char* expected) {
    scene_input_error(sc, "agent '" + a.id + "' step " + std::to_string(step) + " " + field,
                      "is " + std::to_string(v) + "; expected " + expected);
  };
  for (const auto& [field, v] : required)
    if (!std::isfinite(v)) fail(field, v, "a finite number");
  for (const auto& [field, v] : optional)
    if (std::isinf(v)) fail(field, v, "a finite number or NaN (not given)");
}

}  // namespace detail

/// The model input of `sc` (see SceneInputs). The frame is scene_frame_for(sc); the lane graph comes from
/// `cache` (built once per map) and is transformed into the frame; a scenario without a map gets zero lane
/// nodes and N empty candidate lists. Candidates start from each row's `present`, heading and speed.
/// Throws InputError naming the scenario if no agent has a valid step in the observed window, if a target of
/// default_prediction_targets has none (naming the agent), if T_o or T_f are outside 1..the split's,
/// or if a valid step from one before the window to the end of the future window has a non-finite position or
/// velocity or an infinite yaw, length or width (naming agent id, step and field); dyngraph::Error from
/// scene_frame_for and build_lane_graph. Thread-safe (the cache locks itself).
DYNGRAPH_DECL SceneInputs make_scene_inputs(const Scenario& sc, LaneGraphCache& cache, const SceneInputOptions& options)
#if DYNGRAPH_FUNCTION_BODIES
{
  const TimeSplit& split = sc.split;
  const Index T_o = options.observed_steps == 0 ? split.observed_steps : options.observed_steps;
  const Index T_f = options.future_steps == 0 ? split.future_steps : options.future_steps;
  if (T_o < 1 || T_o > split.observed_steps)
    detail::scene_input_error(sc, "observed_steps", std::to_string(T_o) + " is outside 1.." + std::to_string(split.observed_steps));
  if (T_f < 1 || T_f > split.future_steps)
    detail::scene_input_error(sc, "future_steps", std::to_string(T_f) + " is outside 1.." + std::to_string(split.future_steps));
  const Index present = split.present_step();
  const Index first = present - T_o + 1;  // scenario step of window step 0

  SceneInputs in;
  in.scenario_id = sc.id;
  in.split = {T_o, T_f, split.dt};
  std::vector<Index> row_of(sc.agents.size(), -1);
  for (Index a = 0; a < sc.num_agents(); ++a) {
    const Agent& agent = sc.agents[static_cast<std::size_t>(a)];
    for (Index s = first; s <= present; ++s)
      if (agent.is_valid(s)) {
        row_of[static_cast<std::size_t>(a)] = static_cast<Index>(in.agents.size());
        in.agents.push_back(a);
        in.types.push_back(agent.type);
        break;
      }
  }
  if (in.agents.empty())
    detail::scene_input_error(sc, "agents", "no agent has a valid step among the " + std::to_string(T_o) + " observed steps");
  for (Index a : in.agents) {
    const Agent& agent = sc.agents[static_cast<std::size_t>(a)];
    for (Index s = std::max<Index>(first - 1, 0); s <= present + T_f; ++s)
      if (agent.is_valid(s)) detail::check_model_state(sc, agent, s);
  }
  for (Index a : default_prediction_targets(sc)) {
    const Index row = row_of[static_cast<std::size_t>(a)];
    if (row < 0)
      detail::scene_input_error(sc, "agent '" + sc.agents[static_cast<std::size_t>(a)].id + "'",
                                "is a prediction target but has no valid observed step");
    in.targets.push_back(row);
  }
  in.frame = scene_frame_for(sc);
  const SceneFrame& frame = in.frame;

  const auto N = static_cast<Index>(in.agents.size());
  in.history = RowMatrix<float>::Zero(N * T_o, kAgentStepFeatureCount);
  in.history_padding = ad::Mask::Constant(N, T_o, true);
  in.present.resize(N, 2);
  in.heading.resize(N, 2);
  in.speed.resize(N, 1);
  std::vector<CandidateQuery> queries;
  for (Index i = 0; i < N; ++i) {
    const Agent& agent = sc.agents[static_cast<std::size_t>(in.agents[static_cast<std::size_t>(i)])];
    const auto cls = static_cast<Index>(agent_class(agent.type));
    Eigen::Vector2d previous = Eigen::Vector2d::Zero();
    Index last = -1;  // last valid window step
    for (Index s = 0; s < T_o; ++s) {
      const Index step = first + s;
      if (!agent.is_valid(step)) continue;
      const AgentState& st = agent.at(step);
      const Eigen::Vector2d p = frame.point({st.x, st.y}), v = frame.vector({st.vx, st.vy});
      const double yaw = frame.yaw(agent_heading(agent, step));
      const Eigen::Vector2d d = last < 0 ? Eigen::Vector2d::Zero() : Eigen::Vector2d(p - previous);
      auto f = in.history.row(i * T_o + s);
      f << static_cast<float>(d.x()), static_cast<float>(d.y()), static_cast<float>(v.x()), static_cast<float>(v.y()),
          static_cast<float>(std::cos(yaw)), static_cast<float>(std::sin(yaw)),
          static_cast<float>(std::isnan(st.length) ? 0.0 : st.length), static_cast<float>(std::isnan(st.width) ? 0.0 : st.width),
          0.f, 0.f, 0.f, 0.f, 1.f;
      f(8 + cls) = 1.f;
      in.history_padding(i, s) = false;
      previous = p;
      last = s;
    }
    const AgentState& st = agent.at(first + last);
    const double yaw = frame.yaw(agent_heading(agent, first + last));
    in.present.row(i) << previous.x(), previous.y();
    in.heading.row(i) << std::cos(yaw), std::sin(yaw);
    const double speed = std::hypot(st.vx, st.vy);
    in.speed(i, 0) = static_cast<float>(speed);
    queries.push_back({previous, yaw, speed, is_vehicle(agent.type)});
  }

  const std::shared_ptr<const LaneGraphCache::Entry> lanes = cache.get(sc.map);
  in.lanes = transformed(lanes->graph, frame);
  in.lane_features = lane_node_features<float>(in.lanes);
  CandidateOptions candidate_options = options.candidates;
  if (!candidate_options.horizon_s) candidate_options.horizon_s = static_cast<double>(T_f) * split.dt;
  in.candidates = lane_candidates(in.lanes, lanes->road, queries, candidate_options);

  ad::Mask future_valid = ad::Mask::Constant(N, T_f, false);
  Coordinates future = Coordinates::Zero(N * T_f, 2);
  for (Index i = 0; i < N; ++i) {
    const Agent& agent = sc.agents[static_cast<std::size_t>(in.agents[static_cast<std::size_t>(i)])];
    for (Index t = 0; t < T_f; ++t) {
      const Index step = present + 1 + t;
      if (!agent.is_valid(step)) continue;
      const Eigen::Vector2d p = frame.point({agent.at(step).x, agent.at(step).y});
      future.row(i * T_f + t) << p.x(), p.y();
      future_valid(i, t) = true;
    }
  }
  if (future_valid.any()) {
    in.future = std::move(future);
    in.future_valid = std::move(future_valid);
  } else {
    in.future.resize(0, 2);
  }
  return in;
}
#else
;
#endif

/// A Prediction in the dataset frame from a model's scene-frame output: `scene_positions` is
/// (K * |targets| * T_f) x 2 in Prediction row order (mode, target, step), `probabilities` the K mode
/// probabilities (copied as given). Positions are mapped with frame.inverse(); agents are the scenario indices
/// of the targets; yaw comes from yaw_from_positions, starting from each target's dataset-frame present
/// position and heading. num_steps = T_f (Prediction::validate(scenario) needs T_f = the scenario's future
/// steps). Throws dyngraph::Error if K = 0 or the row count does not match.
DYNGRAPH_DECL Prediction to_prediction(const SceneInputs& in, const Coordinates& scene_positions,
                                const Eigen::VectorXd& probabilities)
#if DYNGRAPH_FUNCTION_BODIES
{
  const Index K = probabilities.size(), M = static_cast<Index>(in.targets.size()), T = in.split.future_steps;
  if (K == 0) throw Error("to_prediction: scenario '" + in.scenario_id + "': no mode probabilities");
  if (scene_positions.rows() != K * M * T || scene_positions.cols() != 2)
    throw Error("to_prediction: scenario '" + in.scenario_id + "': positions are " +
                std::to_string(scene_positions.rows()) + " x " + std::to_string(scene_positions.cols()) +
                ", expected (K*targets*T_f) x 2 = " + std::to_string(K * M * T) + " x 2");
  std::vector<Index> agents;
  for (Index row : in.targets) agents.push_back(in.agents[static_cast<std::size_t>(row)]);
  Prediction p = Prediction::zeros(in.scenario_id, std::move(agents), K, T);
  p.probabilities = probabilities;
  const SceneFrame back = in.frame.inverse();
  for (Index r = 0; r < scene_positions.rows(); ++r) {
    const Eigen::Vector2d q = back.point({scene_positions(r, 0), scene_positions(r, 1)});
    p.positions.row(r) << q.x(), q.y();
  }
  p.yaw.resize(p.positions.rows());
  Eigen::VectorXd path_yaw;
  for (Index n = 0; n < M; ++n) {
    const Index row = in.targets[static_cast<std::size_t>(n)];
    const Eigen::Vector2d start = back.point({in.present(row, 0), in.present(row, 1)});
    const double start_yaw = back.yaw(std::atan2(in.heading(row, 1), in.heading(row, 0)));
    for (Index k = 0; k < K; ++k) {
      yaw_from_positions(p.trajectory(k, n), start.x(), start.y(), start_yaw, in.split.dt, path_yaw);
      p.yaw.segment(p.row(k, n, 0), T) = path_yaw;
    }
  }
  return p;
}
#else
;
#endif

}  // namespace dyngraph::forecast
