#pragma once
/// \file
/// The per-state columns that every INTERACTION CSV shares (raw `vehicle_tracks_*.csv` / `pedestrian_tracks_*.csv`
/// and the v1.2 challenge CSVs): track_id, frame_id, timestamp_ms, agent_type, x, y, vx, vy and, for boxes,
/// psi_rad, length, width. Columns are found by header name, in any order; extra columns are ignored.
/// Units: metres, metres per second, radians, milliseconds.

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>

#include "dyngraph/forecast/csv.hpp"
#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error_message.hpp"

namespace dyngraph::forecast::interaction {

/// INTERACTION records at 10 Hz: consecutive frames are 100 ms apart.
inline constexpr std::int64_t kFrameMilliseconds = 100;
/// Largest frame_id the readers accept (about 3,000 years at 10 Hz).
inline constexpr std::int64_t kMaxFrame = 1'000'000'000'000;

/// Positions of the state columns in one file's header.
struct TrackColumns {
  std::size_t track_id = 0, frame_id = 0, timestamp_ms = 0, agent_type = 0, x = 0, y = 0, vx = 0, vy = 0;
  /// psi_rad, length, width: present together (vehicle and challenge files) or absent (pedestrian files).
  std::optional<std::size_t> psi_rad, length, width;

  /// Looks the columns up in `r`'s header. The eight state columns are required; the three box columns are
  /// optional but must come together. Throws InputError (line 1) naming the first missing column.
  static TrackColumns find(const CsvReader& r) {
    TrackColumns c;
    c.track_id = r.require_column("track_id");
    c.frame_id = r.require_column("frame_id");
    c.timestamp_ms = r.require_column("timestamp_ms");
    c.agent_type = r.require_column("agent_type");
    c.x = r.require_column("x");
    c.y = r.require_column("y");
    c.vx = r.require_column("vx");
    c.vy = r.require_column("vy");
    c.psi_rad = r.find_column("psi_rad");
    c.length = r.find_column("length");
    c.width = r.find_column("width");
    if (c.psi_rad || c.length || c.width) {
      r.require_column("psi_rad");
      r.require_column("length");
      r.require_column("width");
    }
    return c;
  }
  bool has_box() const noexcept { return psi_rad.has_value(); }
};

/// One parsed record. `track_id` views the reader's buffer (valid until its next record).
struct TrackRow {
  std::string_view track_id;
  std::int64_t frame_id = 0;
  std::int64_t timestamp_ms = 0;
  AgentType type = AgentType::Unknown;
  AgentState state;
};

/// Parses the current record of `r`. frame_id must lie in [0, kMaxFrame] and timestamp_ms in
/// [0, 100 kMaxFrame]; agent_type must be "car" or "pedestrian/bicycle"; x, y, vx, vy, psi_rad, length and
/// width must pass state_value_problem (state_limits.hpp: finite, |x| <= 1e7 m, boxes in (0, 100] m, ...); a
/// car needs psi_rad, length and width (so the file needs those columns); for pedestrians/bicycles empty box
/// fields give NaN. Throws InputError naming file, line and column.
DYNGRAPH_DECL TrackRow parse_track_row(const CsvReader& r, const TrackColumns& c)
#if DYNGRAPH_FUNCTION_BODIES
{
  TrackRow row;
  row.track_id = r.field(c.track_id);
  if (row.track_id.empty()) r.throw_error(c.track_id, {"empty, expected a track id"});
  row.frame_id = parse_csv_int(r, c.frame_id);
  row.timestamp_ms = parse_csv_int(r, c.timestamp_ms);
  // Bounds far beyond any recording (centuries at 10 Hz) keep frame and time arithmetic free of overflow.
  if (row.frame_id < 0 || row.frame_id > kMaxFrame)
    r.throw_error(c.frame_id, {row.frame_id, " outside 0..", kMaxFrame});
  if (row.timestamp_ms < 0 || row.timestamp_ms > kMaxFrame * kFrameMilliseconds)
    r.throw_error(c.timestamp_ms, {row.timestamp_ms, " outside 0..", kMaxFrame * kFrameMilliseconds});
  const std::string_view type = r.field(c.agent_type);
  if (type == "car") {
    row.type = AgentType::Car;
  } else if (type == "pedestrian/bicycle") {
    row.type = AgentType::PedestrianOrBicycle;
  } else {
    r.throw_error(c.agent_type, {"'", type, "', expected \"car\" or \"pedestrian/bicycle\""});
  }
  row.state.x = parse_csv_state_value(r, c.x, StateQuantity::Position);
  row.state.y = parse_csv_state_value(r, c.y, StateQuantity::Position);
  row.state.vx = parse_csv_state_value(r, c.vx, StateQuantity::Velocity);
  row.state.vy = parse_csv_state_value(r, c.vy, StateQuantity::Velocity);
  if (c.has_box()) {
    // Pedestrians/bicycles may leave the box empty (NaN); a value that is written must be plausible.
    const bool required = row.type == AgentType::Car;
    auto box_value = [&](std::size_t column, StateQuantity q) {
      return !required && r.field(column).empty() ? std::numeric_limits<double>::quiet_NaN()
                                                  : parse_csv_state_value(r, column, q);
    };
    row.state.yaw = box_value(*c.psi_rad, StateQuantity::Heading);
    row.state.length = box_value(*c.length, StateQuantity::BoxSize);
    row.state.width = box_value(*c.width, StateQuantity::BoxSize);
  } else if (row.type == AgentType::Car) {
    r.throw_error(c.agent_type, {"a car needs psi_rad, length and width columns, which this file lacks"});
  }
  return row;
}
#else
;
#endif

/// Appends the state columns in challenge order: x,y,vx,vy,psi_rad,length,width (NaN box fields stay empty).
inline void append_state_fields(std::string& out, const AgentState& s) {
  const double values[] = {s.x, s.y, s.vx, s.vy, s.yaw, s.length, s.width};
  for (double v : values) {
    out += ',';
    append_csv_double(out, v);
  }
}

}  // namespace dyngraph::forecast::interaction
