#pragma once
/// \file
/// INTERACTION v1.2 multi-agent challenge CSVs, read and written.
///  - train/val (`<Scenario>_train.csv`, `<Scenario>_val.csv`): case_id, track_id, frame_id, timestamp_ms,
///    agent_type, x, y, vx, vy, psi_rad, length, width; frames 1..40 of each case.
///  - test (`<Scenario>_obs.csv`): the same plus interesting_agent and track_to_predict; frames 1..10 only.
/// Columns are found by header name (any order, extra columns ignored). A file yields one Scenario per case_id,
/// in order of first appearance, with TimeSplit::interaction() (10 observed + 30 future steps, step =
/// frame_id - 1). Test cases keep all 40 steps, the 30 future ones invalid. Agents are keyed by (agent_type,
/// track_id), ids kept as strings, in order of first appearance; steps without a row are invalid.
/// Units: metres, m/s, radians; timestamps milliseconds in the file, seconds in Scenario::first_timestamp_s.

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

/// Which variant of the challenge CSV.
enum class ChallengeKind {
  TrainVal,  ///< 12 columns, 40 frames per case
  Test,      ///< 14 columns (interesting_agent, track_to_predict), 10 observed frames per case
};

/// The cases of one challenge CSV.
struct ChallengeCsv {
  ChallengeKind kind = ChallengeKind::TrainVal;
  std::vector<Scenario> cases;
};

/// The scenario name of a challenge file name: `DR_USA_Intersection_EP0_val.csv` -> `DR_USA_Intersection_EP0`;
/// also FJMP's per-case names (`<Scenario>_train_12.csv`, `<Scenario>_obs_3.csv`). Other names give their stem.
DYNGRAPH_DECL std::string location_from_challenge_file_name(const std::filesystem::path& path)
#if DYNGRAPH_FUNCTION_BODIES
{
  std::string_view name;
  const std::string file = path.filename().string();
  name = file;
  if (name.size() < 4 || name.substr(name.size() - 4) != ".csv") return path.stem().string();
  name.remove_suffix(4);
  // An optional "_<digits>" case suffix, then "_train", "_val" or "_obs".
  if (const auto us = name.rfind('_'); us != std::string_view::npos && us + 1 < name.size() &&
                                        name.substr(us + 1).find_first_not_of("0123456789") == std::string_view::npos)
    name = name.substr(0, us);
  for (std::string_view split : {"_train", "_val", "_obs"})
    if (name.size() > split.size() && name.substr(name.size() - split.size()) == split)
      return std::string(name.substr(0, name.size() - split.size()));
  return path.stem().string();
}
#else
;
#endif

/// Parses a challenge CSV held in memory; `file` names it in errors, `location` becomes Scenario::location.
/// The kind is Test if the header has interesting_agent and track_to_predict, else TrainVal. Throws InputError
/// naming file, line and column for: missing columns, malformed or non-finite numbers, an unknown agent_type,
/// a frame outside 1..40 (1..10 for test files), a repeated (case_id, agent_type, track_id, frame_id), a
/// timestamp off the case's 10 Hz clock, role flags that are not 0/1 or change within a track, and a test case
/// without exactly one interesting agent.
DYNGRAPH_DECL ChallengeCsv parse_challenge_csv(std::string_view text, const std::string& file, const std::string& location)
#if DYNGRAPH_FUNCTION_BODIES
{
  CsvReader r(text, file);
  const std::size_t case_col = r.require_column("case_id");
  const TrackColumns cols = TrackColumns::find(r);
  if (!cols.has_box()) r.require_column("psi_rad");
  const std::optional<std::size_t> ego_col = r.find_column("interesting_agent");
  const std::optional<std::size_t> predict_col = r.find_column("track_to_predict");
  if (ego_col.has_value() != predict_col.has_value())
    r.require_column(ego_col ? "track_to_predict" : "interesting_agent");

  ChallengeCsv out;
  out.kind = ego_col ? ChallengeKind::Test : ChallengeKind::TrainVal;
  const TimeSplit split = TimeSplit::interaction();
  const std::int64_t max_frame = out.kind == ChallengeKind::Test ? split.observed_steps : split.total_steps();
  struct CaseState {
    std::int64_t base_ms = 0;       // timestamp of frame 1
    std::uint64_t first_line = 0;
    // (type, track id) -> index in Scenario::agents, keyed by agent_key: the hash map type of case_index, not a
    // std::map of its own (each distinct map type is another set of instantiations in every including file).
    std::unordered_map<std::string, std::size_t> agents;
    Index egos = 0;
  };
  std::unordered_map<std::string, std::size_t> case_index;
  constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  std::size_t current_case = kNone, current_agent = kNone;
  std::vector<CaseState> states;
  // One key per (type, track id): the type's value as the first character, then the id.
  auto agent_key = [](AgentType type, std::string_view id) {
    std::string key(1, static_cast<char>(type));
    key += id;
    return key;
  };
  auto flag = [&](std::size_t col) {
    const std::int64_t v = parse_csv_int(r, col);
    if (v != 0 && v != 1) r.throw_error(col, {"'", r.field(col), "', expected 0 or 1"});
    return v == 1;
  };

  while (r.next_record()) {
    const std::string_view case_id = r.field(case_col);
    if (case_id.empty()) r.throw_error(case_col, {"empty, expected a case id"});
    const TrackRow row = parse_track_row(r, cols);
    if (row.frame_id < 1 || row.frame_id > max_frame)
      r.throw_error(cols.frame_id, {"frame ", row.frame_id, " outside 1..", max_frame,
                                    out.kind == ChallengeKind::Test ? " (test file)" : ""});
    // Rows come grouped by case and track in practice: reuse the previous row's case and agent when they match,
    // so the hash lookups (and their string keys) are paid once per track, not once per row.
    if (current_case == kNone || out.cases[current_case].id != case_id) {
      auto [it, inserted] = case_index.try_emplace(std::string(case_id), out.cases.size());
      if (inserted) {
        Scenario& sc = out.cases.emplace_back();
        sc.id = std::string(case_id);
        sc.location = location;
        sc.split = split;
        sc.first_frame = 1;
        CaseState& cs = states.emplace_back();
        cs.base_ms = row.timestamp_ms - kFrameMilliseconds * (row.frame_id - 1);
        cs.first_line = r.line();
        sc.first_timestamp_s = static_cast<double>(cs.base_ms) / 1000.0;
      }
      current_case = it->second;
      current_agent = kNone;
    }
    Scenario& sc = out.cases[current_case];
    CaseState& cs = states[current_case];
    const std::int64_t expected_ms = cs.base_ms + kFrameMilliseconds * (row.frame_id - 1);
    if (row.timestamp_ms != expected_ms)
      r.throw_error(cols.timestamp_ms, {"expected ", expected_ms, " for frame ", row.frame_id, " of case ", sc.id,
                                        " (10 Hz), found ", row.timestamp_ms});
    if (current_agent == kNone || sc.agents[current_agent].id != row.track_id ||
        sc.agents[current_agent].type != row.type) {
      auto [ait, new_agent] = cs.agents.try_emplace(agent_key(row.type, row.track_id), sc.agents.size());
      if (new_agent) {
        Agent& a = sc.agents.emplace_back();
        a.id = std::string(row.track_id);
        a.type = row.type;
        a.states.assign(static_cast<std::size_t>(split.total_steps()), AgentState{});
        a.valid.assign(static_cast<std::size_t>(split.total_steps()), 0);
        if (ego_col) {
          a.roles.is_ego = flag(*ego_col);
          a.roles.to_predict = flag(*predict_col);
          if (a.roles.is_ego) ++cs.egos;
          if (cs.egos > 1) r.throw_error(*ego_col, {"case ", sc.id, " has a second interesting agent"});
        }
      }
      current_agent = ait->second;
    }
    Agent& a = sc.agents[current_agent];
    if (ego_col && (flag(*ego_col) != a.roles.is_ego || flag(*predict_col) != a.roles.to_predict))
      r.throw_error(flag(*ego_col) != a.roles.is_ego ? *ego_col : *predict_col,
                    {"changes within track '", a.id, "' of case ", sc.id});
    const auto step = static_cast<std::size_t>(row.frame_id - 1);
    if (a.valid[step])
      r.throw_error(cols.frame_id,
                    {"duplicate (case_id, track_id, frame_id) = (", sc.id, ", ", a.id, ", ", row.frame_id, ")"});
    a.valid[step] = 1;
    a.states[step] = row.state;
  }
  if (ego_col)
    for (std::size_t i = 0; i < out.cases.size(); ++i)
      if (states[i].egos != 1)
        dyngraph::detail::throw_input_error(file, InputError::Location::at_line(states[i].first_line),
                                            {"interesting_agent"},
                                            {"case ", out.cases[i].id, " has no interesting agent, expected exactly one"});
  return out;
}
#else
;
#endif

/// Reads a challenge CSV from disk; the location is taken from the file name.
inline ChallengeCsv read_challenge_csv(const std::filesystem::path& path) {
  const std::string text = read_text_file(path);
  return read_guarded(path.string(),
                      [&] { return parse_challenge_csv(text, path.string(), location_from_challenge_file_name(path)); });
}

/// Formats cases as a challenge CSV (header, then per case, per agent, per valid step one row, steps in time
/// order). Step t is written as frame_id t + 1 at timestamp_ms first_timestamp_s * 1000 + 100 t, whatever
/// Scenario::first_frame says (challenge cases count frames from 1). TrainVal writes all split.total_steps() steps; Test writes only the observed steps plus
/// interesting_agent / track_to_predict (0 or 1) — future states are not part of a test file and are dropped.
/// Numbers are written in the shortest form that parses back exactly; NaN box fields as empty fields.
/// Throws dyngraph::Error for a case whose split is not 10 + 30 steps at 0.1 s, an agent type other than car and
/// pedestrian/bicycle, a non-finite state in a valid step, or a car without a finite box.
DYNGRAPH_DECL std::string format_challenge_csv(std::span<const Scenario> cases, ChallengeKind kind)
#if DYNGRAPH_FUNCTION_BODIES
{
  std::string out = "case_id,track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width";
  out += kind == ChallengeKind::Test ? ",interesting_agent,track_to_predict\n" : "\n";
  const TimeSplit expected = TimeSplit::interaction();
  for (const Scenario& sc : cases) {
    if (sc.split.observed_steps != expected.observed_steps || sc.split.future_steps != expected.future_steps ||
        std::abs(sc.split.dt - expected.dt) > 1e-12)
      throw Error("challenge CSV writer: case " + sc.id + " is not 10 + 30 steps at 10 Hz");
    const auto first_ms = static_cast<std::int64_t>(std::llround(sc.first_timestamp_s * 1000.0));
    const Index steps = kind == ChallengeKind::Test ? sc.split.observed_steps : sc.split.total_steps();
    for (const Agent& a : sc.agents) {
      if (a.type != AgentType::Car && a.type != AgentType::PedestrianOrBicycle)
        throw Error("challenge CSV writer: agent " + a.id + " of case " + sc.id + " has type '" +
                    std::string(to_string(a.type)) + "', expected car or pedestrian/bicycle");
      for (Index t = 0; t < steps; ++t) {
        if (!a.is_valid(t)) continue;
        const AgentState& s = a.at(t);
        if (!std::isfinite(s.x) || !std::isfinite(s.y) || !std::isfinite(s.vx) || !std::isfinite(s.vy) ||
            (a.type == AgentType::Car &&
             (!std::isfinite(s.yaw) || !std::isfinite(s.length) || !std::isfinite(s.width))))
          throw Error("challenge CSV writer: agent " + a.id + " of case " + sc.id + " has a non-finite state at step " +
                      std::to_string(t));
        append_csv_field(out, sc.id);
        out += ',';
        append_csv_field(out, a.id);
        out += ',';
        append_csv_int(out, t + 1);
        out += ',';
        append_csv_int(out, first_ms + kFrameMilliseconds * t);
        out += ',';
        out += to_string(a.type);
        append_state_fields(out, s);
        if (kind == ChallengeKind::Test) {
          out += a.roles.is_ego ? ",1" : ",0";
          out += a.roles.to_predict ? ",1" : ",0";
        }
        out += '\n';
      }
    }
  }
  return out;
}
#else
;
#endif

/// Writes cases as a challenge CSV with write_file_atomically (see format_challenge_csv).
inline void write_challenge_csv(const std::filesystem::path& path, std::span<const Scenario> cases, ChallengeKind kind) {
  write_file_atomically(path, format_challenge_csv(cases, kind));
}

}  // namespace dyngraph::forecast::interaction
