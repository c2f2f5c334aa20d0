#pragma once
/// \file
/// Raw INTERACTION recordings: `recorded_trackfiles/<Scenario>/vehicle_tracks_NNN.csv` (11 columns, with
/// psi_rad, length, width) and `pedestrian_tracks_NNN.csv` (the first 8 columns). Columns are found by header
/// name. Every track is one block of rows with contiguous frames (10 Hz, timestamp_ms = first + 100 per frame).
/// cut_into_cases() turns a recording into 4 s cases (Scenarios) like the challenge CSVs; format_track_file() and
/// write_track_file() write either layout back.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "dyngraph/forecast/csv.hpp"
#include "dyngraph/forecast/interaction/track_columns.hpp"
#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/util/atomic_file.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/input_file.hpp"

namespace dyngraph::forecast::interaction {

/// One recorded track: states at frames first_frame, first_frame + 1, ... (no gaps).
struct RecordedTrack {
  std::string id;  ///< track_id as written ("1", "P1")
  AgentType type = AgentType::Unknown;
  std::int64_t first_frame = 0;
  std::int64_t first_timestamp_ms = 0;
  std::vector<AgentState> states;  ///< metres, m/s, radians; yaw/length/width NaN for pedestrians/bicycles

  std::int64_t last_frame() const { return first_frame + static_cast<std::int64_t>(states.size()) - 1; }
};

/// Parses a track file held in memory; `file` names it in errors. Throws InputError naming file, line and
/// column for: missing columns, malformed or non-finite numbers, an unknown agent_type, a track whose rows are
/// not one block, a repeated (track_id, frame_id), a gap in a track's frames, a timestamp that is not
/// first + 100 ms per frame, or a track that changes agent_type.
DYNGRAPH_DECL std::vector<RecordedTrack> parse_track_file(std::string_view text, const std::string& file)
#if DYNGRAPH_FUNCTION_BODIES
{
  CsvReader r(text, file);
  const TrackColumns cols = TrackColumns::find(r);
  std::vector<RecordedTrack> tracks;
  std::unordered_map<std::string, std::size_t> seen;  // track id -> index in tracks
  while (r.next_record()) {
    const TrackRow row = parse_track_row(r, cols);
    RecordedTrack* cur = tracks.empty() ? nullptr : &tracks.back();
    if (cur == nullptr || cur->id != row.track_id) {
      const std::string id(row.track_id);
      if (seen.count(id))
        r.throw_error(cols.track_id,
                      {"track '", id, "' appears again after other tracks; the rows of a track must form one block"});
      seen.emplace(id, tracks.size());
      RecordedTrack& t = tracks.emplace_back();
      t.id = id;
      t.type = row.type;
      t.first_frame = row.frame_id;
      t.first_timestamp_ms = row.timestamp_ms;
      t.states.push_back(row.state);
      continue;
    }
    if (row.type != cur->type)
      r.throw_error(cols.agent_type, {"track '", cur->id, "' changes agent_type from '", to_string(cur->type), "' to '",
                                      to_string(row.type), "'"});
    const std::int64_t expected = cur->last_frame() + 1;
    if (row.frame_id <= cur->last_frame())
      r.throw_error(cols.frame_id, {"duplicate or out-of-order (track_id, frame_id) = (", cur->id, ", ", row.frame_id,
                                    "); expected frame ", expected});
    if (row.frame_id != expected)
      r.throw_error(cols.frame_id,
                    {"frames of track '", cur->id, "' are not contiguous: expected ", expected, ", found ", row.frame_id});
    const std::int64_t expected_ms = cur->first_timestamp_ms + kFrameMilliseconds * (row.frame_id - cur->first_frame);
    if (row.timestamp_ms != expected_ms)
      r.throw_error(cols.timestamp_ms,
                    {"expected ", expected_ms, " for frame ", row.frame_id, " (10 Hz), found ", row.timestamp_ms});
    cur->states.push_back(row.state);
  }
  return tracks;
}
#else
;
#endif

/// Reads a track file from disk (see parse_track_file).
inline std::vector<RecordedTrack> read_track_file(const std::filesystem::path& path) {
  const std::string text = read_text_file(path);
  return read_guarded(path.string(), [&] { return parse_track_file(text, path.string()); });
}

/// The two raw layouts: vehicle_tracks (11 columns, with psi_rad, length, width) and pedestrian_tracks (8).
enum class TrackFileKind { Vehicle, Pedestrian };

/// Formats tracks as a raw track file in the given layout: the header in the official column order, then each
/// track's rows as one block, frames first_frame, first_frame + 1, ... at first_timestamp_ms + 100 ms per frame.
/// Numbers are written in the shortest form that parses back exactly (the official files use the same form).
/// Throws dyngraph::Error for a non-finite position or velocity, a Vehicle-layout track without a finite box,
/// or a Pedestrian-layout track whose type is not pedestrian/bicycle.
DYNGRAPH_DECL std::string format_track_file(std::span<const RecordedTrack> tracks, TrackFileKind kind)
#if DYNGRAPH_FUNCTION_BODIES
{
  std::string out = "track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy";
  out += kind == TrackFileKind::Vehicle ? ",psi_rad,length,width\n" : "\n";
  for (const RecordedTrack& t : tracks) {
    if (kind == TrackFileKind::Pedestrian && t.type != AgentType::PedestrianOrBicycle)
      throw Error("track file writer: track " + t.id + " has type '" + std::string(to_string(t.type)) +
                  "', but a pedestrian_tracks file holds only pedestrian/bicycle tracks");
    for (std::size_t k = 0; k < t.states.size(); ++k) {
      const AgentState& s = t.states[k];
      const auto frame = t.first_frame + static_cast<std::int64_t>(k);
      const bool finite_motion = std::isfinite(s.x) && std::isfinite(s.y) && std::isfinite(s.vx) && std::isfinite(s.vy);
      const bool finite_box = std::isfinite(s.yaw) && std::isfinite(s.length) && std::isfinite(s.width);
      if (!finite_motion || (kind == TrackFileKind::Vehicle && !finite_box))
        throw Error("track file writer: track " + t.id + " has a non-finite state at frame " + std::to_string(frame));
      append_csv_field(out, t.id);
      out += ',';
      append_csv_int(out, frame);
      out += ',';
      append_csv_int(out, t.first_timestamp_ms + kFrameMilliseconds * static_cast<std::int64_t>(k));
      out += ',';
      out += to_string(t.type);
      if (kind == TrackFileKind::Vehicle) {
        append_state_fields(out, s);
      } else {
        for (double v : {s.x, s.y, s.vx, s.vy}) {
          out += ',';
          append_csv_double(out, v);
        }
      }
      out += '\n';
    }
  }
  return out;
}
#else
;
#endif

/// Writes tracks as a raw track file with write_file_atomically (see format_track_file).
inline void write_track_file(const std::filesystem::path& path, std::span<const RecordedTrack> tracks,
                             TrackFileKind kind) {
  write_file_atomically(path, format_track_file(tracks, kind));
}

/// How to cut a recording into cases.
struct CaseCutOptions {
  TimeSplit split = TimeSplit::interaction();  ///< steps per case: observed + future
  std::int64_t stride_frames = 40;              ///< frames between the starts of consecutive cases
  std::string location;                         ///< Scenario::location of every case (the scenario name)
};

/// Cuts tracks (from one recording, frames on one clock) into cases of split.total_steps() frames, starting at
/// the smallest frame and advancing by stride_frames while the whole window lies inside the recording. A case
/// holds every track with at least one state in its window (invalid steps elsewhere) and is kept only if some
/// agent is valid at the present step (windows without one are skipped without being built, so time and memory
/// are bounded by the tracks and the cases, not by gaps between frame numbers). Case ids are "1", "2", ... in
/// time order; the map is left null.
/// Throws dyngraph::Error if stride_frames < 1.
DYNGRAPH_DECL std::vector<Scenario> cut_into_cases(std::span<const RecordedTrack> tracks, const CaseCutOptions& options = {})
#if DYNGRAPH_FUNCTION_BODIES
{
  if (options.stride_frames < 1) throw Error("cut_into_cases: stride_frames must be at least 1");
  std::vector<Scenario> cases;
  if (tracks.empty()) return cases;
  std::int64_t lo = tracks.front().first_frame, hi = tracks.front().last_frame();
  for (const RecordedTrack& t : tracks) {
    lo = std::min(lo, t.first_frame);
    hi = std::max(hi, t.last_frame());
  }
  const Index steps = options.split.total_steps();
  const std::int64_t present = options.split.present_step();
  const auto step_ms = static_cast<std::int64_t>(std::llround(options.split.dt * 1000.0));
  // The first window start on the stride grid, at or after `from`, in which some track can be present: gaps
  // in the recording are jumped over, so the work is bounded by the tracks and the kept cases (frames 1 and
  // 1e12 would otherwise mean 2.5e10 empty windows).
  auto next_start = [&](std::int64_t from) -> std::optional<std::int64_t> {
    std::optional<std::int64_t> target;
    for (const RecordedTrack& t : tracks) {
      if (t.last_frame() < from + present) continue;  // over before any later window's present frame
      const std::int64_t earliest = std::max(from, t.first_frame - present);
      if (!target || earliest < *target) target = earliest;
    }
    if (!target) return std::nullopt;
    const std::int64_t behind = *target - from;
    return from + (behind + options.stride_frames - 1) / options.stride_frames * options.stride_frames;
  };
  for (std::optional<std::int64_t> s = next_start(lo); s && *s + steps - 1 <= hi; s = next_start(*s + options.stride_frames)) {
    const std::int64_t start = *s;
    Scenario sc;
    sc.location = options.location;
    sc.split = options.split;
    sc.first_frame = start;
    bool has_present = false, has_time = false;
    for (const RecordedTrack& t : tracks) {
      const std::int64_t a = std::max(start, t.first_frame), b = std::min(start + steps - 1, t.last_frame());
      if (a > b) continue;
      if (!has_time) {
        sc.first_timestamp_s = static_cast<double>(t.first_timestamp_ms + step_ms * (start - t.first_frame)) / 1000.0;
        has_time = true;
      }
      Agent agent;
      agent.id = t.id;
      agent.type = t.type;
      agent.states.assign(static_cast<std::size_t>(steps), AgentState{});
      agent.valid.assign(static_cast<std::size_t>(steps), 0);
      for (std::int64_t f = a; f <= b; ++f) {
        const auto step = static_cast<std::size_t>(f - start);
        agent.states[step] = t.states[static_cast<std::size_t>(f - t.first_frame)];
        agent.valid[step] = 1;
      }
      has_present = has_present || agent.is_valid(options.split.present_step());
      sc.agents.push_back(std::move(agent));
    }
    if (!has_present) continue;
    sc.id = std::to_string(cases.size() + 1);
    cases.push_back(std::move(sc));
  }
  return cases;
}
#else
;
#endif

}  // namespace dyngraph::forecast::interaction
