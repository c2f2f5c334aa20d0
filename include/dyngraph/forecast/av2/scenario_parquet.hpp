#pragma once
/// \file
/// Argoverse 2 motion-forecasting scenarios from their parquet files (`scenario_<id>.parquet`: one row per
/// track and timestep; columns as av2-api's scenario_serialization writes them).
///
/// Mapping to Scenario: scenario_id -> id, city -> location, TimeSplit::argoverse2() (50 + 60 steps at 10 Hz),
/// first_frame 0 (AV2 has no frame numbers: step = timestep), first_timestamp_s = start_timestamp / 1e9 (the
/// file's timestamps are nanoseconds; timestep k is at start + k (end - start) / (num_timestamps - 1)).
/// Agents in order of first appearance, with the file's string track_id; object_type -> AgentType;
/// object_category -> roles.category; roles.is_ego for track "AV"; roles.to_predict for scored and focal tracks.
/// States: position_x/y, velocity_x/y (metres, m/s), heading -> yaw (radians); AV2 has no box, so length and
/// width stay NaN. Steps without a row are invalid (valid 0, default state).
///
/// Checked, each an InputError naming the file, the row and the column: all needed columns present with
/// usable types and no nulls; timestep in 0..109 and each (track, timestep) once; `observed` true exactly for
/// timesteps below 50; object_type and object_category known values, constant per track; scenario-level
/// columns equal on every row; num_timestamps == 110; focal_track_id names a track of category FOCAL; positions,
/// velocities and headings plausible by the rule every reader shares (state_limits.hpp).
/// Thread safety: pure functions.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "dyngraph/forecast/parquet/reader.hpp"
#include "dyngraph/forecast/parquet/table.hpp"
#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/forecast/state_limits.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/input_file.hpp"

namespace dyngraph::forecast::av2 {

/// The id of the ego vehicle's track in every AV2 scenario.
inline constexpr std::string_view ego_track_id = "AV";

namespace detail {

/// A numeric column as doubles (AV2 writers store the timestamps as DOUBLE or INT64).
inline std::vector<double> numeric_column(const parquet::Table& t, std::string_view name) {
  const parquet::Column& c = t.column(name);
  if (const auto* d = std::get_if<std::vector<double>>(&c.values)) return *d;
  if (const auto* i = std::get_if<std::vector<std::int64_t>>(&c.values)) return std::vector<double>(i->begin(), i->end());
  throw InputError(t.source, InputError::Location::none(), "column '" + std::string(name) + "'",
                   "expected a numeric column, got " + parquet::to_string(c.type));
}

}  // namespace detail

/// The columns read_scenario needs (pass as ReadOptions::columns to skip the others).
inline std::vector<std::string> scenario_columns() {
  return {"observed",   "track_id",   "object_type",  "object_category", "timestep",        "position_x",
          "position_y", "heading",    "velocity_x",   "velocity_y",      "scenario_id",     "start_timestamp",
          "end_timestamp", "num_timestamps", "focal_track_id", "city"};
}

/// Builds a Scenario (without a map) from an AV2 scenario table. Throws InputError as described above.
DYNGRAPH_DECL Scenario scenario_from_table(const parquet::Table& t)
#if DYNGRAPH_FUNCTION_BODIES
{
  const std::string& file = t.source;
  auto fail = [&](Index row, std::string_view column, const std::string& problem) -> void {
    throw InputError(file, InputError::Location::none(),
                     "row " + std::to_string(row) + ", column '" + std::string(column) + "'", problem);
  };
  for (const std::string& name : scenario_columns()) {
    const parquet::Column& c = t.column(name);
    for (Index r = 0; r < c.size(); ++r)
      if (c.is_null(r)) fail(r, name, "null value");
  }
  const auto& observed = t.bools("observed");
  const auto& track_id = t.strings("track_id");
  const auto& object_type = t.strings("object_type");
  const auto& category = t.int64s("object_category");
  const auto& timestep = t.int64s("timestep");
  const auto& px = t.doubles("position_x");
  const auto& py = t.doubles("position_y");
  const auto& heading = t.doubles("heading");
  const auto& vx = t.doubles("velocity_x");
  const auto& vy = t.doubles("velocity_y");
  const auto& scenario_id = t.strings("scenario_id");
  const auto& focal = t.strings("focal_track_id");
  const auto& city = t.strings("city");
  const auto& num_timestamps = t.int64s("num_timestamps");
  const std::vector<double> start = detail::numeric_column(t, "start_timestamp");
  const std::vector<double> end = detail::numeric_column(t, "end_timestamp");

  Scenario s;
  s.split = TimeSplit::argoverse2();
  s.first_frame = 0;
  const Index steps = s.num_steps();
  if (t.num_rows == 0) throw InputError(file, InputError::Location::none(), "rows", "the scenario table is empty");
  s.id = scenario_id[0];
  s.location = city[0];
  s.first_timestamp_s = start[0] / 1e9;

  std::unordered_map<std::string, std::size_t> agent_of;
  for (Index r = 0; r < t.num_rows; ++r) {
    const auto i = static_cast<std::size_t>(r);
    if (scenario_id[i] != s.id) fail(r, "scenario_id", "differs from row 0 ('" + scenario_id[i] + "' vs '" + s.id + "')");
    if (city[i] != s.location) fail(r, "city", "differs from row 0");
    if (focal[i] != focal[0]) fail(r, "focal_track_id", "differs from row 0");
    if (start[i] != start[0] || end[i] != end[0]) fail(r, "start_timestamp", "timestamps differ from row 0");
    if (num_timestamps[i] != steps)
      fail(r, "num_timestamps", std::to_string(num_timestamps[i]) + ", expected " + std::to_string(steps));
    const std::int64_t step = timestep[i];
    if (step < 0 || step >= steps) fail(r, "timestep", std::to_string(step) + " is outside 0.." + std::to_string(steps - 1));
    if (observed[i] != (step < s.split.observed_steps))
      fail(r, "observed", std::string(observed[i] ? "true" : "false") + " at timestep " + std::to_string(step) +
                              ", expected true exactly below " + std::to_string(s.split.observed_steps));
    const auto type = agent_type_from_string(object_type[i]);
    if (!type || *type == AgentType::Car || *type == AgentType::PedestrianOrBicycle)
      fail(r, "object_type", "'" + object_type[i] + "' is not an Argoverse 2 object type");
    if (category[i] < 0 || category[i] > 3)
      fail(r, "object_category", std::to_string(category[i]) + " is outside 0..3");

    auto [it, inserted] = agent_of.emplace(track_id[i], s.agents.size());
    if (inserted) {
      Agent a;
      a.id = track_id[i];
      a.type = *type;
      a.roles.category = static_cast<TrackCategory>(category[i]);
      a.roles.is_ego = a.id == ego_track_id;
      a.roles.to_predict = a.roles.category == TrackCategory::Scored || a.roles.category == TrackCategory::Focal;
      a.states.assign(static_cast<std::size_t>(steps), AgentState{});
      a.valid.assign(static_cast<std::size_t>(steps), 0);
      s.agents.push_back(std::move(a));
    }
    Agent& a = s.agents[it->second];
    if (a.type != *type) fail(r, "object_type", "changes within track '" + a.id + "'");
    if (a.roles.category != static_cast<TrackCategory>(category[i]))
      fail(r, "object_category", "changes within track '" + a.id + "'");
    const auto k = static_cast<std::size_t>(step);
    if (a.valid[k]) fail(r, "timestep", "track '" + a.id + "' has timestep " + std::to_string(step) + " twice");
    a.valid[k] = 1;
    const struct {
      std::string_view column;
      StateQuantity quantity;
      double value;
    } values[] = {{"position_x", StateQuantity::Position, px[i]}, {"position_y", StateQuantity::Position, py[i]},
                  {"velocity_x", StateQuantity::Velocity, vx[i]}, {"velocity_y", StateQuantity::Velocity, vy[i]},
                  {"heading", StateQuantity::Heading, heading[i]}};
    for (const auto& v : values)
      if (auto problem = state_value_problem(v.quantity, v.value)) fail(r, v.column, *problem);
    AgentState& st = a.states[k];
    st.x = px[i];
    st.y = py[i];
    st.vx = vx[i];
    st.vy = vy[i];
    st.yaw = heading[i];
  }
  const Agent* f = s.find_agent(focal[0]);
  if (!f) fail(0, "focal_track_id", "'" + focal[0] + "' is not a track of the scenario");
  if (f->roles.category != TrackCategory::Focal)
    fail(0, "focal_track_id", "track '" + focal[0] + "' does not have object_category 3 (FOCAL_TRACK)");
  return s;
}
#else
;
#endif

/// Parses the bytes of a `scenario_<id>.parquet` held in memory (only the needed columns); `file` names it in
/// errors. The map is left null.
inline Scenario parse_scenario(std::string_view bytes, const std::string& file) {
  parquet::ReadOptions opt;
  opt.columns = scenario_columns();
  return scenario_from_table(parquet::read_parquet_bytes(bytes, file, opt));
}

/// Reads `scenario_<id>.parquet` (only the needed columns). The map is left null.
inline Scenario read_scenario(const std::filesystem::path& parquet_path) {
  parquet::ReadOptions opt;
  opt.columns = scenario_columns();
  const parquet::Table table = parquet::read_parquet(parquet_path, opt);
  return read_guarded(parquet_path.string(), [&] { return scenario_from_table(table); });
}

}  // namespace dyngraph::forecast::av2
