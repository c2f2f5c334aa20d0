#pragma once
/// \file
/// INTERACTION multi-agent submission CSV (INTERPRET challenge): one `<Scenario>_sub.csv` per scenario with
/// columns case_id, track_id, frame_id, timestamp_ms, track_to_predict, interesting_agent, x1, y1, psi_rad1, ...,
/// xK, yK, psi_radK (K <= 6, mode 1 the most confident), one row per (case, track, future frame).
/// The reader finds columns by header name (any order, extra columns such as agent_type ignored) and accepts
/// rows in any order; the writer emits the column order above, cases in the given order, agents in prediction
/// order, frames ascending. Metres, radians; timestamps in milliseconds. Pure functions (thread safe); results
/// own their data.

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "dyngraph/forecast/csv.hpp"
#include "dyngraph/forecast/interaction/track_columns.hpp"
#include "dyngraph/forecast/metrics/yaw_from_positions.hpp"
#include "dyngraph/forecast/prediction.hpp"
#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/forecast/submission/case_ids.hpp"
#include "dyngraph/util/atomic_file.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/input_file.hpp"

namespace dyngraph::forecast {

/// Most modes the challenge accepts.
inline constexpr Index kInteractionMaxModes = 6;

/// One track of a submission case: K modes of T steps. `positions` is (K*T) x 2 with row k*T + t; `yaw` K*T.
struct SubmissionTrack {
  std::string track_id;
  bool track_to_predict = false;
  bool interesting_agent = false;
  Coordinates positions;
  Eigen::VectorXd yaw;
};

/// One case of a submission file.
struct SubmissionCase {
  std::string case_id;
  std::string file;             ///< source file (for error messages; empty when built in memory)
  std::uint64_t first_line = 0; ///< line of the case's first row in `file`
  Index num_modes = 0, num_steps = 0;
  std::int64_t first_frame = 0;  ///< frame_id of step 0 (11 for the challenge)
  std::vector<SubmissionTrack> tracks;
};

/// The submission file name the challenge expects for a scenario (location): `<location>_sub.csv`.
inline std::string interaction_submission_file_name(const std::string& location) { return location + "_sub.csv"; }

/// Formats the rows of `predictions[i]` for `cases[i]` (same length; each prediction valid for its case, at
/// most 6 modes; every prediction must have the same K). Yaw: the prediction's, else yaw_from_positions.hpp.
/// track_to_predict is the agent's role, or 1 for every predicted agent when no agent of the case has the
/// role (train/val data); interesting_agent is the ego role. Throws dyngraph::Error on a mismatch.
DYNGRAPH_DECL std::string format_interaction_submission(std::span<const Scenario> cases, std::span<const Prediction> predictions)
#if DYNGRAPH_FUNCTION_BODIES
{
  if (cases.size() != predictions.size())
    throw Error("submission writer: " + std::to_string(cases.size()) + " cases but " +
                std::to_string(predictions.size()) + " predictions");
  const Index K = predictions.empty() ? 1 : predictions[0].num_modes;
  if (K > kInteractionMaxModes)
    throw Error("submission writer: " + std::to_string(K) + " modes, the INTERACTION challenge accepts at most 6");
  std::string out = "case_id,track_id,frame_id,timestamp_ms,track_to_predict,interesting_agent";
  for (Index k = 1; k <= K; ++k) {
    const std::string m = std::to_string(k);
    out += ",x" + m + ",y" + m + ",psi_rad" + m;
  }
  out += '\n';
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const Scenario& sc = cases[c];
    const Prediction& given = predictions[c];
    given.validate(&sc);
    if (given.num_modes != K)
      throw Error("submission writer: case '" + sc.id + "' has " + std::to_string(given.num_modes) +
                  " modes, the first case has " + std::to_string(K));
    Prediction with_yaw;
    const Prediction* p = &given;
    if (!given.has_yaw()) {
      with_yaw = given;
      fill_yaw_from_positions(with_yaw, sc);
      p = &with_yaw;
    }
    bool any_target = false;
    for (const Agent& a : sc.agents) any_target = any_target || a.roles.to_predict;
    const Index first_step = sc.split.present_step() + 1;
    const auto base_ms = static_cast<std::int64_t>(std::llround(sc.first_timestamp_s * 1000.0));
    const auto step_ms = static_cast<std::int64_t>(std::llround(sc.split.dt * 1000.0));
    for (Index n = 0; n < p->num_agents(); ++n) {
      const Agent& a = sc.agents[static_cast<std::size_t>(p->agents[static_cast<std::size_t>(n)])];
      for (Index t = 0; t < p->num_steps; ++t) {
        append_csv_field(out, sc.id);
        out += ',';
        append_csv_field(out, a.id);
        out += ',';
        append_csv_int(out, sc.first_frame + first_step + t);
        out += ',';
        append_csv_int(out, base_ms + step_ms * (first_step + t));
        out += (!any_target || a.roles.to_predict) ? ",1" : ",0";
        out += a.roles.is_ego ? ",1" : ",0";
        for (Index k = 0; k < K; ++k) {
          const Index r = p->row(k, n, t);
          out += ',';
          append_csv_double(out, p->positions(r, 0));
          out += ',';
          append_csv_double(out, p->positions(r, 1));
          out += ',';
          append_csv_double(out, p->yaw[r]);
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

/// Writes format_interaction_submission(...) to `path` atomically.
inline void write_interaction_submission(const std::filesystem::path& path, std::span<const Scenario> cases,
                                         std::span<const Prediction> predictions) {
  write_file_atomically(path, format_interaction_submission(cases, predictions));
}

/// Parses a submission CSV held in memory (`file` names it in errors). Cases in order of first appearance,
/// tracks in order of first appearance within their case. Throws InputError naming file, line and column for:
/// a missing column (case_id, track_id, frame_id, timestamp_ms, track_to_predict, interesting_agent, x1, y1,
/// psi_rad1), a mode with only some of x/y/psi_rad or a gap in the mode numbers, a malformed number or one
/// state_limits.hpp refuses (NaN, |x| > 1e7 m, |psi| > 4 pi), a frame_id outside 0..1e12 or a timestamp
/// outside +-1e14 ms, a flag that is not 0/1 or changes within a track, a repeated (case, track, frame), two
/// spellings of one case or track id ("1" and "1.0"), a timestamp off the 100 ms frame clock of its case, and a track whose frames are not the same consecutive range as the
/// case's other tracks.
DYNGRAPH_DECL std::vector<SubmissionCase> parse_interaction_submission(std::string_view text, const std::string& file)
#if DYNGRAPH_FUNCTION_BODIES
{
  CsvReader r(text, file);
  const std::size_t case_col = r.require_column("case_id"), track_col = r.require_column("track_id");
  const std::size_t frame_col = r.require_column("frame_id"), ts_col = r.require_column("timestamp_ms");
  const std::size_t predict_col = r.require_column("track_to_predict");
  const std::size_t ego_col = r.require_column("interesting_agent");
  struct ModeColumns {
    std::size_t x, y, psi;
  };
  std::vector<ModeColumns> modes;
  for (Index k = 1; k <= kInteractionMaxModes + 1; ++k) {
    const std::string m = std::to_string(k);
    const auto x = r.find_column("x" + m), y = r.find_column("y" + m), psi = r.find_column("psi_rad" + m);
    if (!x && !y && !psi) {
      for (Index later = k + 1; later <= kInteractionMaxModes + 1; ++later)
        if (r.find_column("x" + std::to_string(later)))
          throw InputError(file, InputError::Location::at_line(1), "x" + m,
                           "missing column, but mode " + std::to_string(later) + " is present (modes must be 1..K)");
      break;
    }
    if (k > kInteractionMaxModes)
      throw InputError(file, InputError::Location::at_line(1), "x" + m, "more than 6 modes, the challenge accepts 1..6");
    modes.push_back({r.require_column("x" + m), r.require_column("y" + m), r.require_column("psi_rad" + m)});
  }
  if (modes.empty()) r.require_column("x1");
  const Index K = static_cast<Index>(modes.size());

  struct Row {
    double x, y, psi;
  };
  struct TrackAcc {
    std::string id;
    bool to_predict = false, ego = false;
    std::map<std::int64_t, std::vector<Row>> frames;  // frame -> K rows
  };
  struct CaseAcc {
    std::string id;
    std::uint64_t first_line = 0;
    std::int64_t clock_ms = 0;  // timestamp_ms - 100 * frame_id, constant within a case
    std::vector<TrackAcc> tracks;
    std::unordered_map<std::string, std::size_t> track_index;
    IdSpellings track_spellings;
  };
  std::vector<CaseAcc> cases;
  std::unordered_map<std::string, std::size_t> case_index;
  IdSpellings case_spellings;
  auto flag = [&](std::size_t col) {
    const std::int64_t v = parse_csv_int(r, col);
    if (v != 0 && v != 1) throw r.error(col, "'" + std::string(r.field(col)) + "', expected 0 or 1");
    return v == 1;
  };
  while (r.next_record()) {
    const std::string_view cid = r.field(case_col), tid = r.field(track_col);
    if (cid.empty()) throw r.error(case_col, "empty, expected a case id");
    if (tid.empty()) throw r.error(track_col, "empty, expected a track id");
    const std::int64_t frame = parse_csv_int(r, frame_col), ts = parse_csv_int(r, ts_col);
    // Bounds far beyond any recording keep the clock arithmetic (100 * frame, ts - 100 * frame) exact.
    constexpr std::int64_t max_ms = interaction::kMaxFrame * interaction::kFrameMilliseconds;
    if (frame < 0 || frame > interaction::kMaxFrame)
      throw r.error(frame_col, std::to_string(frame) + " outside 0.." + std::to_string(interaction::kMaxFrame));
    if (ts < -max_ms || ts > max_ms) throw r.error(ts_col, std::to_string(ts) + " outside +-" + std::to_string(max_ms));
    if (auto earlier = case_spellings.conflict(cid))
      throw r.error(case_col, "'" + std::string(cid) + "' and '" + *earlier + "' name the same case");
    auto [cit, new_case] = case_index.try_emplace(std::string(cid), cases.size());
    if (new_case) {
      CaseAcc& c = cases.emplace_back();
      c.id = std::string(cid);
      c.first_line = r.line();
      c.clock_ms = ts - 100 * frame;
    }
    CaseAcc& c = cases[cit->second];
    if (ts - 100 * frame != c.clock_ms)
      throw r.error(ts_col, "expected " + std::to_string(c.clock_ms + 100 * frame) + " for frame " +
                                std::to_string(frame) + " of case " + c.id + " (100 ms per frame), found " +
                                std::to_string(ts));
    if (auto earlier = c.track_spellings.conflict(tid))
      throw r.error(track_col, "'" + std::string(tid) + "' and '" + *earlier + "' name the same track of case " + c.id);
    auto [tit, new_track] = c.track_index.try_emplace(std::string(tid), c.tracks.size());
    const bool to_predict = flag(predict_col), ego = flag(ego_col);
    if (new_track) {
      TrackAcc& t = c.tracks.emplace_back();
      t.id = std::string(tid);
      t.to_predict = to_predict;
      t.ego = ego;
    }
    TrackAcc& t = c.tracks[tit->second];
    if (to_predict != t.to_predict) throw r.error(predict_col, "changes within track '" + t.id + "' of case " + c.id);
    if (ego != t.ego) throw r.error(ego_col, "changes within track '" + t.id + "' of case " + c.id);
    std::vector<Row> values(static_cast<std::size_t>(K));
    for (Index k = 0; k < K; ++k) {
      const ModeColumns& mc = modes[static_cast<std::size_t>(k)];
      values[static_cast<std::size_t>(k)] = {parse_csv_state_value(r, mc.x, StateQuantity::Position),
                                             parse_csv_state_value(r, mc.y, StateQuantity::Position),
                                             parse_csv_state_value(r, mc.psi, StateQuantity::Heading)};
    }
    if (!t.frames.emplace(frame, std::move(values)).second)
      throw r.error(frame_col, "duplicate (case_id, track_id, frame_id) = (" + c.id + ", " + t.id + ", " +
                                   std::to_string(frame) + ")");
  }

  std::vector<SubmissionCase> out;
  out.reserve(cases.size());
  for (CaseAcc& c : cases) {
    SubmissionCase& sc = out.emplace_back();
    sc.case_id = c.id;
    sc.file = file;
    sc.first_line = c.first_line;
    sc.num_modes = K;
    const TrackAcc& first = c.tracks.front();
    sc.first_frame = first.frames.begin()->first;
    sc.num_steps = static_cast<Index>(first.frames.size());
    for (TrackAcc& t : c.tracks) {
      const std::int64_t lo = t.frames.begin()->first, hi = t.frames.rbegin()->first;
      if (lo != sc.first_frame || static_cast<Index>(t.frames.size()) != sc.num_steps ||
          hi - lo + 1 != static_cast<std::int64_t>(t.frames.size()))
        throw InputError(file, InputError::Location::at_line(c.first_line), "frame_id",
                         "track '" + t.id + "' of case " + c.id + " has frames " + std::to_string(lo) + ".." +
                             std::to_string(hi) + " (" + std::to_string(t.frames.size()) + " rows), expected " +
                             std::to_string(sc.num_steps) + " consecutive frames from " +
                             std::to_string(sc.first_frame) + " like track '" + first.id + "'");
      SubmissionTrack& st = sc.tracks.emplace_back();
      st.track_id = t.id;
      st.track_to_predict = t.to_predict;
      st.interesting_agent = t.ego;
      st.positions.resize(K * sc.num_steps, 2);
      st.yaw.resize(K * sc.num_steps);
      Index step = 0;
      for (const auto& [frame, values] : t.frames) {
        for (Index k = 0; k < K; ++k) {
          const Row& v = values[static_cast<std::size_t>(k)];
          st.positions(k * sc.num_steps + step, 0) = v.x;
          st.positions(k * sc.num_steps + step, 1) = v.y;
          st.yaw[k * sc.num_steps + step] = v.psi;
        }
        ++step;
      }
    }
  }
  return out;
}
#else
;
#endif

/// Reads a submission CSV from disk.
inline std::vector<SubmissionCase> read_interaction_submission(const std::filesystem::path& path) {
  const std::string text = read_text_file(path);
  return read_guarded(path.string(), [&] { return parse_interaction_submission(text, path.string()); });
}

namespace detail {

/// The scenario agent a submission track id names (ids compared in canonical form; vehicles preferred when a
/// vehicle and a pedestrian share an id), or -1.
inline Index agent_for_track(const Scenario& gt, const std::string& track_id) {
  const std::string want = canonical_id(track_id);
  Index found = -1;
  for (Index a = 0; a < gt.num_agents(); ++a) {
    const Agent& agent = gt.agents[static_cast<std::size_t>(a)];
    if (canonical_id(agent.id) != want) continue;
    if (found < 0 || (is_vehicle(agent.type) && !is_vehicle(gt.agents[static_cast<std::size_t>(found)].type))) found = a;
  }
  return found;
}

}  // namespace detail

/// The Prediction a submission case makes for `gt` (same case id in canonical form, frames right after the
/// present, T = gt's future steps, every track an agent of gt). Probabilities are uniform (the format has
/// none; mode 1 is only "the most confident"). Throws InputError naming the submission file and the case's
/// first line otherwise.
DYNGRAPH_DECL Prediction to_prediction(const SubmissionCase& sub, const Scenario& gt)
#if DYNGRAPH_FUNCTION_BODIES
{
  auto fail = [&](const std::string& field, const std::string& problem) {
    throw InputError(sub.file, InputError::Location::at_line(sub.first_line), field, "case " + sub.case_id + ": " + problem);
  };
  if (canonical_id(sub.case_id) != canonical_id(gt.id)) fail("case_id", "matched with ground-truth case " + gt.id);
  const std::int64_t want_frame = gt.first_frame + gt.split.present_step() + 1;
  if (sub.first_frame != want_frame)
    fail("frame_id", "predictions start at frame " + std::to_string(sub.first_frame) + ", expected " +
                         std::to_string(want_frame) + " (the first future frame)");
  if (sub.num_steps != gt.split.future_steps)
    fail("frame_id", std::to_string(sub.num_steps) + " frames per track, expected " +
                         std::to_string(gt.split.future_steps));
  std::vector<Index> agents;
  for (const SubmissionTrack& t : sub.tracks) {
    const Index a = detail::agent_for_track(gt, t.track_id);
    if (a < 0) fail("track_id", "track '" + t.track_id + "' is not an agent of the ground truth");
    agents.push_back(a);
  }
  Prediction p = Prediction::zeros(gt.id, agents, sub.num_modes, sub.num_steps);
  p.yaw.resize(p.positions.rows());
  for (Index n = 0; n < p.num_agents(); ++n) {
    const SubmissionTrack& t = sub.tracks[static_cast<std::size_t>(n)];
    for (Index k = 0; k < sub.num_modes; ++k) {
      p.trajectory(k, n) = t.positions.middleRows(k * sub.num_steps, sub.num_steps);
      p.yaw.segment(p.row(k, n, 0), sub.num_steps) = t.yaw.segment(k * sub.num_steps, sub.num_steps);
    }
  }
  return p;
}
#else
;
#endif

}  // namespace dyngraph::forecast
