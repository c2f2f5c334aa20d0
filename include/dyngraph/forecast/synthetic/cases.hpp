#pragma once
/// \file
/// Cutting INTERACTION-style cases out of simulation runs. A run simulates `warmup_steps` (so traffic fills
/// the map), then a case window of `split.total_steps()` steps (10 observed + 30 future at 10 Hz) starts every
/// `stride_steps` steps. A case holds every agent seen in its window, with validity per step (agents enter and
/// leave), one ego (`is_ego`: a vehicle observed at all steps, drawn at random) and as targets (`to_predict`)
/// every vehicle observed at all steps, the ego included — the roles of the INTERACTION test set. Vehicles are
/// numbered "1", "2", ... and pedestrians/cyclists "P1", "P2", ... per case, in order of appearance.
/// Runs are seeded from (seed, run index), so the cases depend only on the map kind, seed and options.
/// Thread safety: pure functions of their arguments.

#include <algorithm>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/forecast/synthetic/maps.hpp"
#include "dyngraph/forecast/synthetic/simulation.hpp"
#include "dyngraph/util/compiled_functions.hpp"

namespace dyngraph::forecast::synthetic {

/// How cases are cut from runs.
struct CaseOptions {
  TimeSplit split = TimeSplit::interaction();
  Index warmup_steps = 300;   ///< 30 s of traffic before the first window
  Index stride_steps = 20;    ///< a window starts every 2 s
  Index cases_per_run = 60;   ///< windows per run before a fresh run (new rates, new traffic)
  SimulationConfig simulation;
};

/// Default options for a map kind: arrival rates that keep each kind below its capacity (an unsignalised
/// intersection or a single-lane roundabout saturates long before a two-lane road).
DYNGRAPH_DECL CaseOptions default_case_options(MapKind kind)
#if DYNGRAPH_FUNCTION_BODIES
{
  CaseOptions o;
  switch (kind) {
    case MapKind::Intersection:
    case MapKind::Roundabout:
      o.simulation.vehicle_rate_min = 0.03;
      o.simulation.vehicle_rate_max = 0.12;
      break;
    case MapKind::Crosswalk:
      o.simulation.vehicle_rate_min = 0.04;
      o.simulation.vehicle_rate_max = 0.15;
      break;
    case MapKind::Merge:
    case MapKind::LaneChange:
      o.simulation.vehicle_rate_min = 0.08;
      o.simulation.vehicle_rate_max = 0.35;
      break;
  }
  return o;
}
#else
;
#endif

/// The case of the window starting at `start` (length split.total_steps()), or nullopt if no vehicle is
/// observed throughout it. `tracks` must be ordered by first_step (as TrafficSimulation records them) and
/// `max_track_steps` bound every track's length. Draws the ego from `rng`.
DYNGRAPH_DECL std::optional<Scenario> cut_case(const std::vector<Track>& tracks, Index max_track_steps, Index start,
                                        const TimeSplit& split, Rng& rng)
#if DYNGRAPH_FUNCTION_BODIES
{
  const Index T = split.total_steps(), end = start + T;
  auto first = std::lower_bound(tracks.begin(), tracks.end(), start - max_track_steps,
                                [](const Track& tr, Index s) { return tr.first_step < s; });
  Scenario sc;
  sc.split = split;
  sc.first_frame = 1;
  sc.first_timestamp_s = split.dt;
  std::vector<Index> complete;
  Index vehicles = 0, walkers = 0;
  for (auto it = first; it != tracks.end() && it->first_step < end; ++it) {
    const Track& tr = *it;
    if (tr.end_step() <= start) continue;
    Agent a;
    a.type = tr.type;
    a.id = tr.type == AgentType::Car ? std::to_string(++vehicles) : "P" + std::to_string(++walkers);
    a.states.assign(static_cast<std::size_t>(T), AgentState{});
    a.valid.assign(static_cast<std::size_t>(T), 0);
    for (Index t = std::max(start, tr.first_step); t < std::min(end, tr.end_step()); ++t) {
      a.states[static_cast<std::size_t>(t - start)] = tr.states[static_cast<std::size_t>(t - tr.first_step)];
      a.valid[static_cast<std::size_t>(t - start)] = 1;
    }
    if (tr.type == AgentType::Car && tr.first_step <= start && tr.end_step() >= end) {
      a.roles.to_predict = true;
      complete.push_back(static_cast<Index>(sc.agents.size()));
    }
    sc.agents.push_back(std::move(a));
  }
  if (complete.empty()) return std::nullopt;
  sc.agents[static_cast<std::size_t>(complete[static_cast<std::size_t>(rng.below(static_cast<Index>(complete.size())))])]
      .roles.is_ego = true;
  return sc;
}
#else
;
#endif

/// `count` cases on `net`, numbered first_case_id, first_case_id + 1, ... (Scenario::id), located at the map's
/// name and sharing `map` (may be null). Deterministic in (net, seed, options).
DYNGRAPH_DECL std::vector<Scenario> generate_cases(const RoadNetwork& net, std::shared_ptr<const LaneMap> map,
                                            std::uint64_t seed, Index count, const CaseOptions& options = {},
                                            Index first_case_id = 1)
#if DYNGRAPH_FUNCTION_BODIES
{
  std::vector<Scenario> out;
  out.reserve(static_cast<std::size_t>(count));
  const Index T = options.split.total_steps();
  for (std::uint64_t run = 0; static_cast<Index>(out.size()) < count; ++run) {
    SimulationConfig cfg = options.simulation;
    cfg.dt = options.split.dt;
    TrafficSimulation sim(net, derive_seed(seed, 0x52554E, run), cfg);
    Rng roles(derive_seed(seed, 0x524F4C45, run));
    Index windows = 0, empty = 0;
    Index start = options.warmup_steps;
    while (windows < options.cases_per_run && static_cast<Index>(out.size()) < count) {
      while (sim.steps() < start + T) sim.step();
      Index longest = 0;
      for (const Track& tr : sim.tracks()) longest = std::max<Index>(longest, static_cast<Index>(tr.states.size()));
      std::optional<Scenario> sc = cut_case(sim.tracks(), longest, start, options.split, roles);
      start += options.stride_steps;
      ++windows;
      if (!sc) {
        if (++empty > options.cases_per_run) break;  // a map this empty gets a fresh run
        continue;
      }
      sc->id = std::to_string(first_case_id + static_cast<Index>(out.size()));
      sc->location = net.map.name;
      sc->map = map;
      out.push_back(std::move(*sc));
    }
  }
  return out;
}
#else
;
#endif

}  // namespace dyngraph::forecast::synthetic
