#pragma once
/// \file
/// Argoverse 2 multi-world predictions as JSON (until a parquet submission writer exists). It carries what
/// the official parquet holds (scenario_id, track_id, probability, predicted_trajectory_x/y per world):
///
///     {"format": "dyngraph-av2-predictions", "version": 1,
///      "scenarios": [{"scenario_id": "...", "probabilities": [p_1, ..., p_K],
///                     "tracks": [{"track_id": "...", "x": [[T values] x K], "y": [[T values] x K]}]}]}
///
/// One probability vector per scenario, shared by its tracks (worlds); every track has K trajectories of T
/// steps (60 for AV2). Metres in the city frame. Pure functions (thread safe); results own their data.

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <span>
#include <string>
#include <unordered_set>
#include <vector>

#include "dyngraph/forecast/csv.hpp"
#include "dyngraph/forecast/prediction.hpp"
#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/forecast/state_limits.hpp"
#include "dyngraph/util/atomic_file.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/input_file.hpp"
#include "dyngraph/util/json_input.hpp"

namespace dyngraph::forecast {

inline constexpr const char* kAv2PredictionsFormat = "dyngraph-av2-predictions";

/// One scenario of a predictions file: tracks by id, K worlds of T steps, positions (K*T) x 2 per track with
/// row k*T + t.
struct Av2PredictionScenario {
  std::string scenario_id;
  Eigen::VectorXd probabilities;
  Index num_modes = 0, num_steps = 0;
  std::vector<std::string> track_ids;
  std::vector<Coordinates> positions;  ///< one per track
};

/// The JSON document for `predictions[i]` of `cases[i]` (each prediction valid for its case).
DYNGRAPH_DECL nlohmann::json av2_predictions_json(std::span<const Scenario> cases, std::span<const Prediction> predictions)
#if DYNGRAPH_FUNCTION_BODIES
{
  if (cases.size() != predictions.size())
    throw Error("AV2 predictions writer: " + std::to_string(cases.size()) + " scenarios but " +
                std::to_string(predictions.size()) + " predictions");
  nlohmann::json doc;
  doc["format"] = kAv2PredictionsFormat;
  doc["version"] = 1;
  doc["scenarios"] = nlohmann::json::array();
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const Prediction& p = predictions[c];
    p.validate(&cases[c]);
    nlohmann::json s;
    s["scenario_id"] = cases[c].id;
    s["probabilities"] = std::vector<double>(p.probabilities.data(), p.probabilities.data() + p.num_modes);
    s["tracks"] = nlohmann::json::array();
    for (Index n = 0; n < p.num_agents(); ++n) {
      nlohmann::json t;
      t["track_id"] = cases[c].agents[static_cast<std::size_t>(p.agents[static_cast<std::size_t>(n)])].id;
      nlohmann::json xs = nlohmann::json::array(), ys = nlohmann::json::array();
      for (Index k = 0; k < p.num_modes; ++k) {
        std::vector<double> x(static_cast<std::size_t>(p.num_steps)), y(static_cast<std::size_t>(p.num_steps));
        for (Index i = 0; i < p.num_steps; ++i) {
          x[static_cast<std::size_t>(i)] = p.x(k, n, i);
          y[static_cast<std::size_t>(i)] = p.y(k, n, i);
        }
        xs.push_back(std::move(x));
        ys.push_back(std::move(y));
      }
      t["x"] = std::move(xs);
      t["y"] = std::move(ys);
      s["tracks"].push_back(std::move(t));
    }
    doc["scenarios"].push_back(std::move(s));
  }
  return doc;
}
#else
;
#endif

/// Writes av2_predictions_json(...) to `path` atomically.
inline void write_av2_predictions(const std::filesystem::path& path, std::span<const Scenario> cases,
                                  std::span<const Prediction> predictions) {
  write_file_atomically(path, av2_predictions_json(cases, predictions).dump() + "\n");
}

/// Parses a predictions document held in memory (`file` names it in errors). Throws InputError naming the
/// file, the byte offset for malformed JSON, and the JSON pointer of the field otherwise (wrong format tag or
/// version, missing keys or a key twice, wrong types, non-finite numbers, positions state_limits.hpp refuses, tracks with other K or T than the scenario's first
/// track, a probability count other than K, a repeated scenario or track id).
DYNGRAPH_DECL std::vector<Av2PredictionScenario> parse_av2_predictions(std::string_view text, const std::string& file)
#if DYNGRAPH_FUNCTION_BODIES
{
  const nlohmann::json doc = parse_json_input(text, file);
  auto fail = [&](const std::string& pointer, const std::string& problem) -> InputError {
    return InputError(file, InputError::Location::none(), pointer, problem);
  };
  auto member = [&](const nlohmann::json& obj, const std::string& pointer, const char* key) -> const nlohmann::json& {
    if (!obj.is_object()) throw fail(pointer, "expected an object");
    auto it = obj.find(key);
    if (it == obj.end()) throw fail(pointer + "/" + key, "missing");
    return *it;
  };
  auto number = [&](const nlohmann::json& v, const std::string& pointer) {
    if (!v.is_number()) throw fail(pointer, "expected a number, found " + std::string(v.type_name()));
    const double d = v.get<double>();
    if (!std::isfinite(d)) throw fail(pointer, "not finite");
    return d;
  };
  auto position = [&](const nlohmann::json& v, const std::string& pointer) {
    const double d = number(v, pointer);
    if (auto problem = state_value_problem(StateQuantity::Position, d)) throw fail(pointer, *problem);
    return d;
  };
  auto string_of = [&](const nlohmann::json& v, const std::string& pointer) {
    if (!v.is_string()) throw fail(pointer, "expected a string, found " + std::string(v.type_name()));
    return v.get<std::string>();
  };
  auto array_of = [&](const nlohmann::json& v, const std::string& pointer) -> const nlohmann::json& {
    if (!v.is_array()) throw fail(pointer, "expected an array, found " + std::string(v.type_name()));
    return v;
  };
  if (string_of(member(doc, "", "format"), "/format") != kAv2PredictionsFormat)
    throw fail("/format", std::string("expected \"") + kAv2PredictionsFormat + "\"");
  if (number(member(doc, "", "version"), "/version") != 1) throw fail("/version", "expected 1");
  std::vector<Av2PredictionScenario> out;
  std::unordered_set<std::string> scenario_ids;  // repeats are found in linear time, whatever the file's size
  const nlohmann::json& scenarios = array_of(member(doc, "", "scenarios"), "/scenarios");
  for (std::size_t si = 0; si < scenarios.size(); ++si) {
    const std::string sp = "/scenarios/" + std::to_string(si);
    Av2PredictionScenario s;
    s.scenario_id = string_of(member(scenarios[si], sp, "scenario_id"), sp + "/scenario_id");
    if (!scenario_ids.insert(s.scenario_id).second)
      throw fail(sp + "/scenario_id", "scenario '" + s.scenario_id + "' repeated");
    const nlohmann::json& probs = array_of(member(scenarios[si], sp, "probabilities"), sp + "/probabilities");
    s.probabilities.resize(static_cast<Index>(probs.size()));
    for (std::size_t k = 0; k < probs.size(); ++k)
      s.probabilities[static_cast<Index>(k)] = number(probs[k], sp + "/probabilities/" + std::to_string(k));
    s.num_modes = static_cast<Index>(probs.size());
    if (s.num_modes == 0) throw fail(sp + "/probabilities", "empty, expected one probability per world");
    const nlohmann::json& tracks = array_of(member(scenarios[si], sp, "tracks"), sp + "/tracks");
    std::unordered_set<std::string> track_ids;
    for (std::size_t ti = 0; ti < tracks.size(); ++ti) {
      const std::string tp = sp + "/tracks/" + std::to_string(ti);
      const std::string id = string_of(member(tracks[ti], tp, "track_id"), tp + "/track_id");
      if (!track_ids.insert(id).second)
        throw fail(tp + "/track_id", "track '" + id + "' repeated in scenario '" + s.scenario_id + "'");
      const nlohmann::json& xs = array_of(member(tracks[ti], tp, "x"), tp + "/x");
      const nlohmann::json& ys = array_of(member(tracks[ti], tp, "y"), tp + "/y");
      if (static_cast<Index>(xs.size()) != s.num_modes || static_cast<Index>(ys.size()) != s.num_modes)
        throw fail(tp, "expected " + std::to_string(s.num_modes) + " trajectories in x and y (one per probability)");
      Coordinates pos;
      for (Index k = 0; k < s.num_modes; ++k) {
        const std::string xp = tp + "/x/" + std::to_string(k), yp = tp + "/y/" + std::to_string(k);
        const nlohmann::json& xk = array_of(xs[static_cast<std::size_t>(k)], xp);
        const nlohmann::json& yk = array_of(ys[static_cast<std::size_t>(k)], yp);
        if (s.num_steps == 0) s.num_steps = static_cast<Index>(xk.size());
        if (static_cast<Index>(xk.size()) != s.num_steps || static_cast<Index>(yk.size()) != s.num_steps || s.num_steps == 0)
          throw fail(xp, "expected " + std::to_string(std::max<Index>(s.num_steps, 1)) +
                             " steps in x and y as in the first trajectory of the scenario");
        if (k == 0) pos.resize(s.num_modes * s.num_steps, 2);
        for (Index t = 0; t < s.num_steps; ++t) {
          pos(k * s.num_steps + t, 0) = position(xk[static_cast<std::size_t>(t)], xp + "/" + std::to_string(t));
          pos(k * s.num_steps + t, 1) = position(yk[static_cast<std::size_t>(t)], yp + "/" + std::to_string(t));
        }
      }
      s.track_ids.push_back(id);
      s.positions.push_back(std::move(pos));
    }
    out.push_back(std::move(s));
  }
  return out;
}
#else
;
#endif

inline std::vector<Av2PredictionScenario> read_av2_predictions(const std::filesystem::path& path) {
  const std::string text = read_text_file(path);
  return read_guarded(path.string(), [&] { return parse_av2_predictions(text, path.string()); });
}

/// The Prediction of one scenario for `gt` (same id, T = gt's future steps, every track an agent of gt).
/// Probabilities are kept as written (the AV2 metrics check and normalise them). Throws InputError naming
/// `file` and the field otherwise.
DYNGRAPH_DECL Prediction to_prediction(const Av2PredictionScenario& s, const Scenario& gt, const std::string& file)
#if DYNGRAPH_FUNCTION_BODIES
{
  const std::string at = "scenario '" + s.scenario_id + "'";
  if (s.scenario_id != gt.id) throw InputError(file, InputError::Location::none(), "scenario_id", at + " matched with " + gt.id);
  if (s.num_steps != gt.split.future_steps)
    throw InputError(file, InputError::Location::none(), "x", at + ": " + std::to_string(s.num_steps) +
                                                               " steps per trajectory, expected " +
                                                               std::to_string(gt.split.future_steps));
  std::vector<Index> agents;
  for (const std::string& id : s.track_ids) {
    Index found = -1;
    for (Index a = 0; a < gt.num_agents() && found < 0; ++a)
      if (gt.agents[static_cast<std::size_t>(a)].id == id) found = a;
    if (found < 0) throw InputError(file, InputError::Location::none(), "track_id", at + ": track '" + id + "' is not in the scenario");
    agents.push_back(found);
  }
  Prediction p = Prediction::zeros(gt.id, agents, s.num_modes, s.num_steps);
  p.probabilities = s.probabilities;
  for (Index n = 0; n < p.num_agents(); ++n)
    for (Index k = 0; k < s.num_modes; ++k)
      p.trajectory(k, n) = s.positions[static_cast<std::size_t>(n)].middleRows(k * s.num_steps, s.num_steps);
  return p;
}
#else
;
#endif

}  // namespace dyngraph::forecast
