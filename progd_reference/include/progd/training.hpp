#pragma once
/// \file
/// Training ProgD with the library's loop (dyngraph::train::fit):
///  - load_training_data: the cases of a data folder (INTERACTION layout: challenge CSVs or recordings + lanelet2
///    maps, as `progd generate` writes; or Argoverse 2 scenario folders) as model inputs, read from the on-disk
///    cache (progd/scene_cache.hpp) when it has them, else preprocessed (in parallel) and cached. Bad data files
///    are reported (file, line, problem) and skipped, or fatal with `strict`.
///  - split_held_out: a seed-determined held-out fraction when there is no separate validation folder.
///  - forecast_metrics / predict_cases / constant_velocity_metrics: the library's metrics of the model's forecasts on held-out cases (INTERACTION:
///    minJointADE, minJointFDE, minJointMR; AV2: minADE, minFDE = the joint minJADE / minJFDE), and
///    constant-velocity baseline values on the same cases.
///  - train_progd: one sample = one scenario; loss = ProgD's objective (terms joint, mid, marginal,
///    classification); optimizer settings from Config::optimizer (AdamW; weight_decay 0 is Adam); best by
///    minJointFDE (INTERACTION) or minFDE (AV2).
/// Thread safety: the functions are reentrant; train_progd updates the predictor's parameters.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <limits>
#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <vector>

#include "dyngraph/forecast/baselines/constant_velocity.hpp"
#include "dyngraph/forecast/baselines/predict_all.hpp"
#include "dyngraph/forecast/dataset_loader.hpp"
#include "dyngraph/forecast/submission/prediction_scoring.hpp"
#include "dyngraph/train/fit.hpp"
#include "progd/compiled_functions.hpp"
#include "progd/prediction_bytes.hpp"
#include "progd/predictor.hpp"
#include "progd/scene_cache.hpp"

namespace progd {

struct TrainingDataOptions {
  dyngraph::forecast::DatasetFormat format = dyngraph::forecast::DatasetFormat::interaction;
  bool strict = false;                ///< a bad data file is an error (else it is skipped and reported)
  std::filesystem::path cache_dir;    ///< where cache files live; empty: no cache
  int threads = 1;                    ///< preprocessing threads
  std::ostream* messages = &std::cerr;  ///< what was read, skipped or cached; nullptr: say nothing
};

/// What load_training_data did.
struct LoadReport {
  bool cache_hit = false;
  std::filesystem::path cache_file;  ///< empty without a cache
};

/// The default cache folder: $XDG_CACHE_HOME/progd, else $HOME/.cache/progd, else none.
inline std::filesystem::path default_cache_dir() {
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x != nullptr && *x != '\0') return std::filesystem::path(x) / "progd";
  if (const char* h = std::getenv("HOME"); h != nullptr && *h != '\0') return std::filesystem::path(h) / ".cache" / "progd";
  return {};
}

namespace detail {

/// Preprocesses every scenario with at least one target and a ground-truth future (the others cannot train).
PROGD_DECL PreprocessedData preprocess(const std::filesystem::path& data, const Config& config, const TrainingDataOptions& o)
#if PROGD_FUNCTION_BODIES
{
  namespace fc = dyngraph::forecast;
  std::vector<dyngraph::InputError> skipped;
  std::vector<fc::Scenario> scenarios = fc::load_scenarios(data, o.format, o.strict ? nullptr : &skipped);
  PreprocessedData out;
  for (const auto& e : skipped) out.skipped.push_back(e.what());
  std::vector<std::string> errors(scenarios.size());  // entry i written by the thread of case i only
  fc::LaneGraphCache cache;
  const fc::SceneInputOptions options{config.observed_steps, config.future_steps, config.candidates};
  std::vector<std::optional<fc::SceneInputs>> scenes = fc::for_each_case_parallel(
      scenarios.size(), static_cast<unsigned>(std::max(1, o.threads)), [&](std::size_t i) -> std::optional<fc::SceneInputs> {
        try {
          fc::SceneInputs s = fc::make_scene_inputs(scenarios[i], cache, options);
          if (!s.targets.empty() && s.has_future()) return s;
          errors[i] = "case '" + scenarios[i].id + "': no agent to predict with a ground-truth future";
        } catch (const dyngraph::Error& e) {
          errors[i] = "case '" + scenarios[i].id + "': " + e.what();
        }
        return std::nullopt;
      });
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    if (!scenes[i]) {
      if (o.strict) throw dyngraph::Error(data.string() + ": " + errors[i]);
      out.skipped.push_back(errors[i]);
      continue;
    }
    scenarios[i].map.reset();  // the metrics read tracks only
    out.ground_truth.push_back(std::move(scenarios[i]));
    out.scenes.push_back(std::move(*scenes[i]));
  }
  return out;
}
#else
;
#endif

}  // namespace detail

/// The cases of `data` as model inputs for `config` (see the file comment). Prints what it skipped and whether
/// the cache was used to options.messages. Throws dyngraph::Error when no case is usable.
PROGD_DECL PreprocessedData load_training_data(const std::filesystem::path& data, const Config& config,
                                               const TrainingDataOptions& o, LoadReport* report = nullptr)
#if PROGD_FUNCTION_BODIES
{
  LoadReport local;
  LoadReport& r = report != nullptr ? *report : local;
  std::ostream discard(nullptr);  // no buffer: every write is dropped
  std::ostream& msg = o.messages != nullptr ? *o.messages : discard;
  PreprocessedData out;
  std::uint64_t key = 0;
  if (!o.cache_dir.empty()) {
    key = scene_cache_key(data, o.format, config);
    char name[40];
    std::snprintf(name, sizeof name, "%016llx.scenes", static_cast<unsigned long long>(key));
    r.cache_file = o.cache_dir / name;
    if (std::filesystem::is_regular_file(r.cache_file)) {
      try {
        out = read_scene_cache(r.cache_file, key);
        r.cache_hit = true;
      } catch (const dyngraph::InputError& e) {
        msg << "preprocessing cache " << e.what() << "; rebuilding it\n";
      }
    }
  }
  if (!r.cache_hit) {
    out = detail::preprocess(data, config, o);
    if (!r.cache_file.empty()) write_scene_cache(r.cache_file, key, out);
  }
  for (const std::string& s : out.skipped) msg << "skipped: " << s << "\n";
  msg << data.string() << ": " << out.scenes.size() << " cases";
  if (!out.skipped.empty()) msg << ", " << out.skipped.size() << " bad file(s) or case(s) skipped";
  if (r.cache_hit) msg << " (preprocessed inputs from the cache " << r.cache_file.string() << ")";
  else if (!r.cache_file.empty()) msg << " (preprocessed and cached in " << r.cache_file.string() << ")";
  msg << "\n";
  if (out.scenes.empty()) throw dyngraph::Error(data.string() + ": no usable case to train on");
  return out;
}
#else
;
#endif

/// Splits `all` into (train, held out): the held-out cases are the first round(fraction x N) of the order
/// train::epoch_order(train::mix_seed(seed, 0x5EED), 0, N), at least 1 and at most N - 1 (fraction in (0, 1)).
PROGD_DECL std::pair<PreprocessedData, PreprocessedData> split_held_out(PreprocessedData all, double fraction, std::uint64_t seed)
#if PROGD_FUNCTION_BODIES
{
  if (!(fraction > 0 && fraction < 1)) throw dyngraph::Error("validation fraction must be in (0, 1)");
  const auto n = static_cast<Index>(all.scenes.size());
  if (n < 2) throw dyngraph::Error("a held-out split needs at least 2 cases");
  const auto order = dyngraph::train::epoch_order(dyngraph::train::mix_seed(seed, 0x5EED), 0, n);
  const Index held = std::clamp<Index>(static_cast<Index>(std::llround(fraction * static_cast<double>(n))), 1, n - 1);
  std::vector<char> is_held(static_cast<std::size_t>(n), 0);
  for (Index i = 0; i < held; ++i) is_held[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])] = 1;
  PreprocessedData train, val;
  train.skipped = std::move(all.skipped);
  for (Index i = 0; i < n; ++i) {
    PreprocessedData& to = is_held[static_cast<std::size_t>(i)] ? val : train;
    to.ground_truth.push_back(std::move(all.ground_truth[static_cast<std::size_t>(i)]));
    to.scenes.push_back(std::move(all.scenes[static_cast<std::size_t>(i)]));
  }
  return {std::move(train), std::move(val)};
}
#else
;
#endif

/// The metric `train_progd` keeps the best checkpoint by, for a data format.
inline std::string best_metric_name(dyngraph::forecast::DatasetFormat f) {
  return f == dyngraph::forecast::DatasetFormat::av2 ? "minFDE" : "minJointFDE";
}

/// Metrics of `predictions` (one per case of `val`), scored as `progd eval` and `progd metrics` score them
/// (forecast::score_interaction_predictions, score_av2_predictions: the ground truth decides who is evaluated).
/// INTERACTION, official variant: minJointADE, minJointFDE, minJointMR; AV2: minADE, minFDE (the joint minJADE /
/// minJFDE). A case the scoring rejects (e.g. a non-finite forecast of a diverged model) is left out and counted in
/// "skipped_cases"; with no case left the metrics are NaN (never "best").
PROGD_DECL dyngraph::train::Metrics forecast_metrics(const PreprocessedData& val,
                                                     const std::vector<dyngraph::forecast::Prediction>& predictions,
                                                     dyngraph::forecast::DatasetFormat format)
#if PROGD_FUNCTION_BODIES
{
  namespace fc = dyngraph::forecast;
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  // Scores case i alone, appending to `scored`; a rejected case counts as skipped.
  double skipped = 0;
  auto score_each = [&](auto& scored, auto&& score_one) {
    for (std::size_t i = 0; i < predictions.size(); ++i) {
      try {
        const auto one = score_one(std::span<const fc::Scenario>(&val.ground_truth[i], 1),
                                   std::span<const fc::Prediction>(&predictions[i], 1));
        scored.insert(scored.end(), one.begin(), one.end());
      } catch (const dyngraph::Error&) {
        ++skipped;
      }
    }
  };
  dyngraph::train::Metrics m;
  if (format == fc::DatasetFormat::av2) {
    std::vector<fc::Av2CaseMetrics> cases;
    score_each(cases, [](auto gt, auto pred) { return fc::score_av2_predictions(gt, pred); });
    const fc::Av2Summary s = fc::summarize_av2(cases);
    m = {{"minADE", s.min_jade}, {"minFDE", s.min_jfde}};
    if (cases.empty()) m = {{"minADE", kNaN}, {"minFDE", kNaN}};
  } else {
    std::vector<fc::InteractionCaseMetrics> cases;
    score_each(cases, [](auto gt, auto pred) {
      return fc::score_interaction_predictions(gt, pred, gt[0].location, fc::InteractionVariant::Official);
    });
    const fc::InteractionSummary s = fc::summarize_interaction(cases, fc::InteractionVariant::Official);
    m = {{"minJointADE", s.min_joint_ade}, {"minJointFDE", s.min_joint_fde}, {"minJointMR", s.min_joint_mr}};
    if (s.num_cases == 0) m = {{"minJointADE", kNaN}, {"minJointFDE", kNaN}, {"minJointMR", kNaN}};
  }
  m["skipped_cases"] = skipped;
  return m;
}
#else
;
#endif

/// ProgD's forecasts of every case of `val` (chunks of 8 scenes on `threads` threads; forecast::
/// for_each_case_parallel), in case order. An exception of a chunk reaches the caller.
PROGD_DECL std::vector<dyngraph::forecast::Prediction> predict_cases(const Predictor& predictor, const PreprocessedData& val,
                                                                     int threads)
#if PROGD_FUNCTION_BODIES
{
  const std::size_t n = val.scenes.size(), chunk = 8, chunks = (n + chunk - 1) / chunk;
  auto forecasts = dyngraph::forecast::for_each_case_parallel(
      chunks, static_cast<unsigned>(std::max(1, threads)), [&](std::size_t c) {
        const std::size_t first = c * chunk, last = std::min(n, first + chunk);
        return predictor.predict_scenes({val.scenes.begin() + static_cast<std::ptrdiff_t>(first),
                                         val.scenes.begin() + static_cast<std::ptrdiff_t>(last)});
      });
  std::vector<dyngraph::forecast::Prediction> out;
  out.reserve(n);
  for (auto& chunk_forecasts : forecasts)
    for (Forecast& f : chunk_forecasts) out.push_back(std::move(f.prediction));
  return out;
}
#else
;
#endif

/// The constant-velocity baseline's metrics on `val` (the reference ProgD must beat).
PROGD_DECL dyngraph::train::Metrics constant_velocity_metrics(const PreprocessedData& val, dyngraph::forecast::DatasetFormat format)
#if PROGD_FUNCTION_BODIES
{
  const dyngraph::forecast::ConstantVelocityPredictor cv;
  std::vector<dyngraph::forecast::Prediction> predictions;
  for (const auto& gt : val.ground_truth) predictions.push_back(cv.predict(gt));
  return forecast_metrics(val, predictions, format);
}
#else
;
#endif

/// Trains `predictor`'s model on `train` with `loop` (bounds, batches, files; its optimizer fields are replaced
/// by config.optimizer), validating on `val` after every epoch (no validation when `val` is empty).
PROGD_DECL dyngraph::train::TrainResult train_progd(Predictor& predictor, const PreprocessedData& train,
                                                    const PreprocessedData& val, dyngraph::forecast::DatasetFormat format,
                                                    dyngraph::train::TrainOptions loop)
#if PROGD_FUNCTION_BODIES
{
  const Config& config = predictor.config();
  loop.optimizer = dyngraph::train::OptimizerKind::adamw;
  loop.adam.lr = config.optimizer.learning_rate;
  loop.adam.weight_decay = config.optimizer.weight_decay;
  loop.clip_grad_norm = config.optimizer.clip_grad_norm;
  loop.best_metric = best_metric_name(format);
  const Model<float>& model = predictor.model();
  std::vector<SceneBatch<float>> batches(static_cast<std::size_t>(loop.batch_size));  // alive until backward
  auto loss = [&](ad::Tape<float>& tape, const dyngraph::train::Sample& s) {
    SceneBatch<float>& b = batches[static_cast<std::size_t>(s.slot)];
    b = make_scene_batch<float>({train.scenes[static_cast<std::size_t>(s.index)]}, config);
    nn::Rng dropout(s.seed);
    const DecoderOutputs<float> out =
        model.forward(tape, b, {.dropout = config.agent_encoder.dropout > 0 ? &dropout : nullptr});
    const LossTerms<float> t = model.loss(b, out);
    return dyngraph::train::Loss<float>{
        t.total, {{"joint", t.joint}, {"mid", t.mid}, {"marginal", t.marginal}, {"classification", t.classification}}};
  };
  // With several ranks (loop.communicator), rank r forecasts the validation cases [r n / R, (r + 1) n / R) and every
  // rank scores all n forecasts, gathered in case order: the same metrics as in one process.
  dyngraph::train::Communicator* const comm = loop.communicator.get();
  PreprocessedData val_share;
  if (comm != nullptr) {
    const std::size_t n = val.scenes.size(), r = static_cast<std::size_t>(comm->rank()),
                      ranks = static_cast<std::size_t>(comm->size());
    val_share.scenes.assign(val.scenes.begin() + static_cast<std::ptrdiff_t>(r * n / ranks),
                            val.scenes.begin() + static_cast<std::ptrdiff_t>((r + 1) * n / ranks));
  }
  std::function<dyngraph::train::Metrics()> validate;
  if (!val.scenes.empty())
    validate = [&] {
      if (comm == nullptr) return forecast_metrics(val, predict_cases(predictor, val, loop.threads), format);
      std::string mine;
      append_prediction_bytes(predict_cases(predictor, val_share, loop.threads), mine);
      std::vector<dyngraph::forecast::Prediction> all;
      for (const std::string& part : comm->all_gather(mine)) read_prediction_bytes(part, all);
      return forecast_metrics(val, all, format);
    };
  return dyngraph::train::fit(predictor.parameters(), static_cast<Index>(train.scenes.size()), loss, validate, loop);
}
#else
;
#endif

}  // namespace progd
