#pragma once
/// \file
/// `train::fit`: the training loop for any model whose parameters live in an ad::ParameterStore.
///
///     auto loss = [&](ad::Tape<float>& tape, const train::Sample& s) -> train::Loss<float> { ... };
///     auto validate = [&]() -> train::Metrics { return {{"val_loss", ...}}; };
///     train::TrainResult r = train::fit(store, num_samples, loss, validate, options);
///
/// Each epoch visits the num_samples samples in the order epoch_order(seed, epoch), batch_size at a time; a step
/// runs the batch's losses on parallel::DataParallel (options.threads; gradient of the batch mean), checks every
/// loss term of every sample and the gradient norm for NaN/Inf (NonFiniteLossError naming the step and the term;
/// the step is not applied and nothing is saved), clips the global gradient norm, sets the learning rate
/// (lr_plan.hpp) and takes an Adam/AdamW step. After every epoch `validate` (may be empty) returns named
/// metrics; when options.best_metric (lower is better) improves, RUN_DIR/best.safetensors is written. Then
/// RUN_DIR/last.safetensors, and also every checkpoint_every steps. When a bound stops the run between epochs,
/// it validates once more and saves last. Checkpoints are atomic (io::save_checkpoint) and carry the
/// TrainerState, so with options.resume a run killed at any moment continues from its last save and ends with
/// the same weights, bit for bit, as an uninterrupted run with the same thread count (step and epoch bounds).
/// RUN_DIR/log.jsonl gets {"type":"step", "step", "epoch", "loss", "terms", "lr", "grad_norm",
/// "samples_per_second"} every log_every steps and {"type":"epoch" | "final", "step", "epoch", "metrics",
/// "best"} after each validation (json_lines_log.hpp).
///
/// The loss callback runs on several threads at once (one tape each) and must only read shared state. Its
/// Sample::seed is the only randomness a deterministic run may use.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "dyngraph/io/checkpoint.hpp"
#include "dyngraph/optim/adam.hpp"
#include "dyngraph/optim/clip.hpp"
#include "dyngraph/parallel/data_parallel.hpp"
#include "dyngraph/train/epoch_order.hpp"
#include "dyngraph/train/json_lines_log.hpp"
#include "dyngraph/train/loss.hpp"
#include "dyngraph/train/lr_plan.hpp"
#include "dyngraph/train/options.hpp"
#include "dyngraph/train/progress.hpp"
#include "dyngraph/train/trainer_state.hpp"

namespace dyngraph::train {

/// Validation metrics by name (ordered, so logs are stable).
using Metrics = std::map<std::string, double>;

/// How a run ended.
struct TrainResult {
  TrainerState state;       ///< the state saved last (step, epoch, best value)
  Metrics last_metrics;     ///< of the last validation (empty without one)
  bool resumed = false;     ///< continued from a checkpoint
  std::string stop_reason;  ///< "epochs", "max_steps" or "max_minutes"
};

/// RUN_DIR file names (shared with progd/run_dir.hpp).
inline std::filesystem::path last_checkpoint_path(const std::filesystem::path& run_dir) { return run_dir / "last.safetensors"; }
inline std::filesystem::path best_checkpoint_path(const std::filesystem::path& run_dir) { return run_dir / "best.safetensors"; }
inline std::filesystem::path log_path(const std::filesystem::path& run_dir) { return run_dir / "log.jsonl"; }

namespace detail {

template <class Scalar>
std::unique_ptr<optim::Optimizer<Scalar>> make_optimizer(const TrainOptions& o) {
  if (o.optimizer == OptimizerKind::adam) return std::make_unique<optim::Adam<Scalar>>(o.adam);
  return std::make_unique<optim::AdamW<Scalar>>(o.adam);
}

inline void check_options(const TrainOptions& o, Index num_samples) {
  if (num_samples < 1) throw Error("train::fit: the data set is empty");
  if (o.batch_size < 1) throw Error("train::fit: batch_size must be >= 1");
  if (o.threads < 1) throw Error("train::fit: threads must be >= 1");
  if (o.epochs < 0 || o.max_steps < 0 || !(o.max_minutes >= 0))
    throw Error("train::fit: epochs, max_steps and max_minutes must be >= 0");
  if (o.epochs == 0 && o.max_steps == 0 && o.max_minutes == 0)
    throw Error("train::fit: no bound: set epochs, max_steps or max_minutes");
  if (o.log_every < 1) throw Error("train::fit: log_every must be >= 1");
  if (o.checkpoint_every < 0) throw Error("train::fit: checkpoint_every must be >= 0");
  if (!(o.clip_grad_norm >= 0)) throw Error("train::fit: clip_grad_norm must be >= 0");
}

/// The state a resumed run continues from; throws InputError naming the checkpoint if it belongs to another
/// setup (data size, batch size, seed), since the sample order would differ.
inline void check_resumable(const TrainerState& s, const TrainOptions& o, Index num_samples, const std::string& file) {
  auto mismatch = [&](const std::string& key, const std::string& saved, const std::string& now) {
    throw InputError(file, InputError::Location::none(), "trainer." + key,
                     "the checkpoint was written with " + saved + ", this run has " + now +
                         " (resume needs the same data, batch size and seed)");
  };
  if (s.num_samples != num_samples) mismatch("num_samples", std::to_string(s.num_samples), std::to_string(num_samples));
  if (s.batch_size != o.batch_size) mismatch("batch_size", std::to_string(s.batch_size), std::to_string(o.batch_size));
  if (s.seed != o.seed) mismatch("seed", std::to_string(s.seed), std::to_string(o.seed));
}

inline std::string describe(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace detail

/// Trains the parameters of `store` (see the file comment). `loss(ad::Tape<Scalar>&, const Sample&)` returns a
/// Loss<Scalar>; `validate()` returns Metrics (an empty std::function: no validation, no best checkpoint).
/// Throws NonFiniteLossError, InputError for an unusable checkpoint (named), dyngraph::Error for bad options.
template <class Scalar, class LossFn>
TrainResult fit(ad::ParameterStore<Scalar>& store, Index num_samples, LossFn&& loss,
                const std::function<Metrics()>& validate, const TrainOptions& o) {
  using Clock = std::chrono::steady_clock;
  detail::check_options(o, num_samples);
  const auto start = Clock::now();
  const bool files = !o.run_dir.empty();
  std::unique_ptr<optim::Optimizer<Scalar>> opt = detail::make_optimizer<Scalar>(o);
  const Index steps_per_epoch = (num_samples + o.batch_size - 1) / o.batch_size;

  TrainResult result;
  TrainerState& st = result.state;
  if (files && o.resume && std::filesystem::exists(last_checkpoint_path(o.run_dir))) {
    const std::filesystem::path last = last_checkpoint_path(o.run_dir);
    const io::CheckpointInfo info = io::load_checkpoint(last, store, opt.get());
    st = TrainerState::from_json(info.trainer, last.string());
    detail::check_resumable(st, o, num_samples, last.string());
    // store.zero_grad() keeps zero-filled gradients, which count as gradients (optim/optimizer.hpp): in the
    // interrupted run every parameter updated so far held one. Restore that, or a parameter that gets no
    // gradient in the next steps would stand still here while it kept moving (momentum) there.
    for (ad::Parameter<Scalar>& p : store)
      if (p.grad.size() == 0 && opt->state().count(p.name) != 0) p.grad.setZero(p.value.rows(), p.value.cols());
    result.resumed = true;
  } else {
    st.seed = o.seed;
    st.num_samples = num_samples;
    st.batch_size = o.batch_size;
    std::int64_t planned = 0;
    if (o.epochs > 0) planned = o.epochs * steps_per_epoch;
    if (o.max_steps > 0) planned = planned > 0 ? std::min(planned, o.max_steps) : o.max_steps;
    st.planned_steps = planned;
    st.warmup_steps =
        LearningRatePlan::for_bounds(planned, 0, o.warmup_fraction, o.max_warmup_steps, o.min_lr_factor).warmup_steps;
    st.best_metric = o.best_metric;
  }
  st.threads = o.threads;
  LearningRatePlan plan;
  plan.planned_steps = st.planned_steps;
  plan.warmup_steps = st.warmup_steps;
  plan.max_seconds = o.max_minutes * 60.0;
  plan.min_factor = o.min_lr_factor;

  JsonLinesLog log;
  if (files) log = JsonLinesLog(log_path(o.run_dir), result.resumed ? std::optional<std::int64_t>(st.step) : std::nullopt);
  ProgressBar progress(*o.progress_stream, o.progress, o.progress_interval_seconds);
  if (result.resumed)
    progress.message("resuming " + last_checkpoint_path(o.run_dir).string() + " at step " + std::to_string(st.step) +
                     " (epoch " + std::to_string(st.epoch + 1) + ")");
  const double elapsed_before = st.elapsed_seconds;
  auto elapsed = [&] { return elapsed_before + std::chrono::duration<double>(Clock::now() - start).count(); };

  auto save = [&](const std::filesystem::path& path) {
    st.elapsed_seconds = elapsed();
    io::save_checkpoint(path, store, opt.get(), {o.config, st.step, st.epoch, st.to_json()});
  };
  std::int64_t last_validated_step = -1;
  auto run_validation = [&](const char* type) {
    last_validated_step = st.step;
    if (!validate) return;
    result.last_metrics = validate();
    if (st.best_metric.empty() && !result.last_metrics.empty()) st.best_metric = result.last_metrics.begin()->first;
    const auto it = result.last_metrics.find(st.best_metric);
    if (it == result.last_metrics.end())
      throw Error("train::fit: validation returned no metric '" + st.best_metric + "' (options.best_metric)");
    const bool better = std::isfinite(it->second) && (!st.best_value || it->second < *st.best_value);
    if (better) {
      st.best_value = it->second;
      st.best_step = st.step;
    }
    std::ostringstream line;
    line << "validation after step " << st.step << ":";
    for (const auto& [name, value] : result.last_metrics) line << " " << name << " " << value;
    if (better) line << " (best " << st.best_metric << ")";
    progress.message(line.str());
    log.write({{"type", type}, {"step", st.step}, {"epoch", st.epoch + 1}, {"metrics", result.last_metrics},
               {"best", better}});
    if (better && files) save(best_checkpoint_path(o.run_dir));
  };

  parallel::DataParallel<Scalar> dp(o.threads);
  std::vector<Index> order;
  std::int64_t order_epoch = -1;
  std::vector<std::vector<std::pair<std::string, double>>> values;  // per batch slot: (term, value)
  const std::int64_t first_step = st.step;
  bool saved = true;
  while (true) {
    if (o.epochs > 0 && st.epoch >= o.epochs) {
      result.stop_reason = "epochs";
      break;
    }
    if (o.max_steps > 0 && st.step >= o.max_steps) {
      result.stop_reason = "max_steps";
      break;
    }
    if (o.max_minutes > 0 && elapsed() >= o.max_minutes * 60.0) {
      result.stop_reason = "max_minutes";
      break;
    }
    if (order_epoch != st.epoch) {
      order = epoch_order(st.seed, st.epoch, num_samples);
      order_epoch = st.epoch;
    }
    const Index count = std::min(o.batch_size, num_samples - st.position);
    const std::int64_t step = st.step + 1;  // 1-based number of this step
    values.assign(static_cast<std::size_t>(count), {});
    store.zero_grad();
    const double mean_loss = dp.run(store, count, [&](ad::Tape<Scalar>& tape, Index slot) {
      const Sample sample{order[static_cast<std::size_t>(st.position + slot)], slot,
                          mix_seed(st.seed, static_cast<std::uint64_t>(step) * 1000003ull + static_cast<std::uint64_t>(slot))};
      Loss<Scalar> l = loss(tape, sample);
      auto& v = values[static_cast<std::size_t>(slot)];
      v.emplace_back("total", static_cast<double>(l.total.value()(0, 0)));
      for (const auto& [name, var] : l.terms) v.emplace_back(name, static_cast<double>(var.value()(0, 0)));
      return l.total;
    });
    std::vector<std::pair<std::string, double>> means = values.front();
    for (auto& m : means) m.second = 0;
    for (std::size_t slot = 0; slot < values.size(); ++slot) {
      const auto& v = values[slot];
      if (v.size() != means.size())
        throw Error("train::fit: the loss returned different terms for different samples");
      for (std::size_t k = 0; k < v.size(); ++k) {
        if (!std::isfinite(v[k].second))
          throw NonFiniteLossError(step, v[k].first,
                                   detail::describe(v[k].second) + " for sample " +
                                       std::to_string(order[st.position + static_cast<Index>(slot)]));
        means[k].second += v[k].second / static_cast<double>(count);
      }
    }
    const double grad_norm = o.clip_grad_norm > 0 ? optim::clip_grad_norm(store, o.clip_grad_norm)
                                                  : optim::global_grad_norm(store);
    if (!std::isfinite(grad_norm)) throw NonFiniteLossError(step, "gradient norm", detail::describe(grad_norm));
    const double lr = o.adam.lr * plan.factor(st.step, elapsed());
    opt->set_learning_rate(lr);
    opt->step(store);
    st.step = step;
    st.position += count;
    saved = false;

    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    const double rate = static_cast<double>((st.step - first_step) * o.batch_size) / std::max(seconds, 1e-9);
    if (st.step % o.log_every == 0) {
      nlohmann::json terms = nlohmann::json::object();
      for (std::size_t k = 1; k < means.size(); ++k) terms[means[k].first] = means[k].second;
      log.write({{"type", "step"}, {"step", st.step}, {"epoch", st.epoch + 1}, {"loss", mean_loss}, {"terms", terms},
                 {"lr", lr}, {"grad_norm", grad_norm}, {"samples_per_second", rate}});
    }
    double eta = -1;
    const double steps_per_second = static_cast<double>(st.step - first_step) / std::max(seconds, 1e-9);
    if (st.planned_steps > 0) eta = static_cast<double>(st.planned_steps - st.step) / steps_per_second;
    if (o.max_minutes > 0) {
      const double left = o.max_minutes * 60.0 - elapsed();
      eta = eta < 0 ? left : std::min(eta, left);
    }
    progress.update({st.epoch + 1, o.epochs, st.step, st.planned_steps, mean_loss, lr, rate, eta});

    if (st.position >= num_samples) {  // end of the epoch
      run_validation("epoch");
      ++st.epoch;
      st.position = 0;
      if (files) save(last_checkpoint_path(o.run_dir));
      saved = true;
    } else if (o.checkpoint_every > 0 && st.step % o.checkpoint_every == 0) {
      if (files) save(last_checkpoint_path(o.run_dir));
      saved = true;
    }
  }
  if (last_validated_step != st.step && st.step > first_step) run_validation("final");
  if (!saved && files) save(last_checkpoint_path(o.run_dir));
  progress.finish();
  st.elapsed_seconds = elapsed();
  return result;
}

}  // namespace dyngraph::train
