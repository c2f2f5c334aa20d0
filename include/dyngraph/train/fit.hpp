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
/// With options.communicator (train/communicator.hpp) several processes (ranks) share every batch: rank 0's
/// parameters (or its last checkpoint's bytes) are broadcast at start; rank r runs slots [r n / R, (r + 1) n / R)
/// of each n-sample batch on its own DataParallel (options.threads), and the gradients are summed over ranks in
/// rank order, so every rank takes the same step; R ranks x 1 thread give the weights of 1 rank x R threads bit
/// for bit. The per-sample losses are gathered, so NaN/Inf checks and logs see the whole batch on every rank.
/// `validate` runs on every rank and must return the same metrics on all (e.g. each evaluates its part and
/// combines them with sum_over_ranks). Rank 0 alone writes files and the progress display. Every rank must pass
/// the same num_samples and options (checked at start: dyngraph::Error naming the rank). Resuming with another
/// rank count continues correctly but says that the data order changed (each rank's share of the batches, hence
/// the summation order, differs). An exception on one rank leaves the others waiting in a collective: the
/// process owning the communicator must end the job (distributed::MpiSession does).
///
/// The loss callback runs on several threads at once (one tape each) and must only read shared state. Its
/// Sample::seed is the only randomness a deterministic run may use.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "dyngraph/io/checkpoint.hpp"
#include "dyngraph/io/safetensors.hpp"
#include "dyngraph/optim/adam.hpp"
#include "dyngraph/optim/clip.hpp"
#include "dyngraph/parallel/data_parallel.hpp"
#include "dyngraph/train/communicator.hpp"
#include "dyngraph/train/epoch_order.hpp"
#include "dyngraph/train/json_lines_log.hpp"
#include "dyngraph/train/loss.hpp"
#include "dyngraph/train/lr_plan.hpp"
#include "dyngraph/train/options.hpp"
#include "dyngraph/train/progress.hpp"
#include "dyngraph/train/trainer_state.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"
#include "dyngraph/util/function_ref.hpp"
#include "dyngraph/util/input_file.hpp"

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

/// Throws dyngraph::Error naming the first rank whose data size or options differ from rank 0's.
inline void check_same_on_all_ranks(Communicator& comm, const TrainOptions& o, Index num_samples) {
  std::ostringstream mine;
  mine << "num_samples " << num_samples << ", batch_size " << o.batch_size << ", seed " << o.seed << ", epochs "
       << o.epochs << ", max_steps " << o.max_steps << ", max_minutes " << o.max_minutes;
  const std::vector<std::string> all = comm.all_gather(mine.str());
  for (std::size_t r = 1; r < all.size(); ++r)
    if (all[r] != all[0])
      throw Error("train::fit: rank " + std::to_string(r) + " has " + all[r] + "; rank 0 has " + all[0] +
                  " (every rank needs the same data set and options)");
}

/// The checkpoint at `path` as decoded safetensors: read by rank 0 and broadcast when `comm` is set (the other
/// ranks need no access to the run folder).
inline io::TensorFile read_checkpoint_file(const std::filesystem::path& path, Communicator* comm) {
  if (comm == nullptr) return io::load_safetensors(path);
  std::string image;
  if (comm->rank() == 0) image = read_input_file(path);
  broadcast_string(*comm, image);
  return read_guarded(path.string(), [&] { return io::decode_safetensors(image, path.string()); });
}

/// Rank 0's parameter values on every rank.
template <class Scalar>
void broadcast_parameters(ad::ParameterStore<Scalar>& store, Communicator& comm) {
  for (ad::Parameter<Scalar>& p : store)
    comm.broadcast(std::as_writable_bytes(std::span<Scalar>(p.value.data(), static_cast<std::size_t>(p.value.size()))));
}

/// Sums the parameter gradients over ranks (Communicator::sum, rank order) in one flat buffer: the values, then
/// one has-gradient flag per parameter, so a parameter that got a gradient on any rank has one on every rank
/// (as it would after DataParallel::run in one process). `buffer` is reused between steps.
template <class Scalar>
void sum_gradients(ad::ParameterStore<Scalar>& store, Communicator& comm, std::vector<Scalar>& buffer) {
  std::size_t values = 0;
  for (const ad::Parameter<Scalar>& p : store) values += static_cast<std::size_t>(p.value.size());
  buffer.assign(values + static_cast<std::size_t>(store.size()), Scalar(0));
  std::size_t offset = 0;
  for (const ad::Parameter<Scalar>& p : store) {
    if (p.has_grad()) {
      std::copy(p.grad.data(), p.grad.data() + p.grad.size(), buffer.begin() + static_cast<std::ptrdiff_t>(offset));
      buffer[values + static_cast<std::size_t>(p.index)] = Scalar(1);
    }
    offset += static_cast<std::size_t>(p.value.size());
  }
  comm.sum(std::span<Scalar>(buffer));
  offset = 0;
  for (ad::Parameter<Scalar>& p : store) {
    if (buffer[values + static_cast<std::size_t>(p.index)] > Scalar(0)) {
      if (!p.has_grad()) p.grad.resize(p.value.rows(), p.value.cols());
      std::copy(buffer.begin() + static_cast<std::ptrdiff_t>(offset),
                buffer.begin() + static_cast<std::ptrdiff_t>(offset) + p.value.size(), p.grad.data());
    }
    offset += static_cast<std::size_t>(p.value.size());
  }
}

/// Per batch slot: the loss terms (name, value) of its sample, "total" first.
using SlotValues = std::vector<std::vector<std::pair<std::string, double>>>;

/// Slots [first, last) of `values` as bytes (per slot: term count, then name, NUL, 8 bytes of value per term).
inline std::string pack_slots(const SlotValues& values, Index first, Index last) {
  std::string out;
  auto put = [&](const void* p, std::size_t n) { out.append(static_cast<const char*>(p), n); };
  for (Index slot = first; slot < last; ++slot) {
    const auto& v = values[static_cast<std::size_t>(slot)];
    const std::uint64_t terms = v.size();
    put(&terms, sizeof terms);
    for (const auto& [name, value] : v) {
      out += name;
      out += '\0';
      put(&value, sizeof value);
    }
  }
  return out;
}

/// The inverse of pack_slots, into slots [first, last) of `values`.
inline void unpack_slots(const std::string& bytes, Index first, Index last, SlotValues& values) {
  std::size_t at = 0;
  auto get = [&](void* p, std::size_t n) {
    std::memcpy(p, bytes.data() + at, n);
    at += n;
  };
  for (Index slot = first; slot < last; ++slot) {
    auto& v = values[static_cast<std::size_t>(slot)];
    std::uint64_t terms = 0;
    get(&terms, sizeof terms);
    v.resize(static_cast<std::size_t>(terms));
    for (auto& [name, value] : v) {
      const std::size_t end = bytes.find('\0', at);
      name = bytes.substr(at, end - at);
      at = end + 1;
      get(&value, sizeof value);
    }
  }
}

inline std::string describe(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace detail

/// The loss callback of fit: any callable `Loss<Scalar>(ad::Tape<Scalar>&, const Sample&)` (a lambda), referred to
/// for the duration of the call (util/function_ref.hpp), so fit is compiled once per Scalar whatever the callable.
template <class Scalar>
using LossFunction = FunctionRef<Loss<Scalar>(ad::Tape<Scalar>&, const Sample&)>;

/// Trains the parameters of `store` (see the file comment). `loss(ad::Tape<Scalar>&, const Sample&)` returns a
/// Loss<Scalar>; `validate()` returns Metrics (an empty std::function: no validation, no best checkpoint).
/// Throws NonFiniteLossError, InputError for an unusable checkpoint (named), dyngraph::Error for bad options.
/// Scalar is deduced from `store` alone (the callback converts to LossFunction<Scalar>); with DYNGRAPH_COMPILED
/// fit<float> and fit<double> are compiled once, in dyngraph::compiled (the list at the end of this header).
template <class Scalar>
TrainResult fit(ad::ParameterStore<Scalar>& store, Index num_samples, std::type_identity_t<LossFunction<Scalar>> loss,
                const std::function<Metrics()>& validate, const TrainOptions& o) {
  using Clock = std::chrono::steady_clock;
  detail::check_options(o, num_samples);
  const auto start = Clock::now();
  const bool files = !o.run_dir.empty();
  Communicator* const comm = o.communicator.get();
  const int rank = comm != nullptr ? comm->rank() : 0;
  const int ranks = comm != nullptr ? comm->size() : 1;
  const bool writes = files && rank == 0;  // rank 0 alone writes files and shows progress
  if (comm != nullptr) {
    comm->set_step(0);
    detail::check_same_on_all_ranks(*comm, o, num_samples);
  }
  std::unique_ptr<optim::Optimizer<Scalar>> opt = detail::make_optimizer<Scalar>(o);
  const Index steps_per_epoch = (num_samples + o.batch_size - 1) / o.batch_size;

  TrainResult result;
  TrainerState& st = result.state;
  char resuming = writes && o.resume && std::filesystem::exists(last_checkpoint_path(o.run_dir)) ? 1 : 0;
  if (comm != nullptr) comm->broadcast(std::as_writable_bytes(std::span<char>(&resuming, 1)));
  int saved_ranks = ranks;
  if (resuming != 0) {
    const std::filesystem::path last = last_checkpoint_path(o.run_dir);
    const io::CheckpointInfo info = io::load_checkpoint(detail::read_checkpoint_file(last, comm), store, opt.get());
    st = TrainerState::from_json(info.trainer, last.string());
    detail::check_resumable(st, o, num_samples, last.string());
    saved_ranks = st.ranks;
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
    if (comm != nullptr) detail::broadcast_parameters(store, *comm);
  }
  st.threads = o.threads;
  st.ranks = ranks;
  LearningRatePlan plan;
  plan.planned_steps = st.planned_steps;
  plan.warmup_steps = st.warmup_steps;
  plan.max_seconds = o.max_minutes * 60.0;
  plan.min_factor = o.min_lr_factor;

  JsonLinesLog log;
  if (writes) log = JsonLinesLog(log_path(o.run_dir), result.resumed ? std::optional<std::int64_t>(st.step) : std::nullopt);
  std::ostream discard(nullptr);  // the display of ranks other than 0
  ProgressBar progress(rank == 0 ? *o.progress_stream : discard, o.progress, o.progress_interval_seconds);
  if (result.resumed)
    progress.message("resuming " + last_checkpoint_path(o.run_dir).string() + " at step " + std::to_string(st.step) +
                     " (epoch " + std::to_string(st.epoch + 1) + ")");
  if (saved_ranks != ranks)
    progress.message("the data order changed: the checkpoint was written by " + std::to_string(saved_ranks) +
                     " rank(s), this run has " + std::to_string(ranks) +
                     ", so each rank's share of every batch (and the gradient summation order) differs; training "
                     "continues correctly but not bit for bit as with " + std::to_string(saved_ranks));
  const double elapsed_before = st.elapsed_seconds;
  auto elapsed = [&] { return elapsed_before + std::chrono::duration<double>(Clock::now() - start).count(); };
  // Rank 0's clock on every rank: the max_minutes bound and the time-based schedule must agree across ranks.
  auto shared_elapsed = [&] {
    double t = elapsed();
    if (comm != nullptr) comm->broadcast(std::as_writable_bytes(std::span<double>(&t, 1)));
    return t;
  };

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
    if (better && writes) save(best_checkpoint_path(o.run_dir));
  };

  parallel::DataParallel<Scalar> dp(o.threads);
  std::vector<Index> order;
  std::int64_t order_epoch = -1;
  detail::SlotValues values;        // per batch slot: (term, value)
  std::vector<Scalar> reduce_buffer;  // sum_gradients
  const std::int64_t first_step = st.step;
  bool saved = true;
  // Each step zeroes the gradients it read (Optimizer::Gradients::zero), so they are zero at every step's start.
  store.zero_grad();
  while (true) {
    if (o.epochs > 0 && st.epoch >= o.epochs) {
      result.stop_reason = "epochs";
      break;
    }
    if (o.max_steps > 0 && st.step >= o.max_steps) {
      result.stop_reason = "max_steps";
      break;
    }
    if (o.max_minutes > 0 && shared_elapsed() >= o.max_minutes * 60.0) {
      result.stop_reason = "max_minutes";
      break;
    }
    if (order_epoch != st.epoch) {
      order = epoch_order(st.seed, st.epoch, num_samples);
      order_epoch = st.epoch;
    }
    const Index count = std::min(o.batch_size, num_samples - st.position);
    const std::int64_t step = st.step + 1;  // 1-based number of this step
    if (comm != nullptr) comm->set_step(step);
    const Index first_slot = rank * count / ranks, end_slot = (rank + 1) * count / ranks;
    values.assign(static_cast<std::size_t>(count), {});
    double loss_sum = dp.run_slice(store, first_slot, end_slot - first_slot, count, [&](ad::Tape<Scalar>& tape, Index slot) {
      const Sample sample{order[static_cast<std::size_t>(st.position + slot)], slot,
                          mix_seed(st.seed, static_cast<std::uint64_t>(step) * 1000003ull + static_cast<std::uint64_t>(slot))};
      Loss<Scalar> l = loss(tape, sample);
      auto& v = values[static_cast<std::size_t>(slot)];
      v.emplace_back("total", static_cast<double>(l.total.value()(0, 0)));
      for (const auto& [name, var] : l.terms) v.emplace_back(name, static_cast<double>(var.value()(0, 0)));
      return l.total;
    });
    if (comm != nullptr) {
      const std::vector<std::string> slots = comm->all_gather(detail::pack_slots(values, first_slot, end_slot));
      for (int r = 0; r < ranks; ++r) detail::unpack_slots(slots[static_cast<std::size_t>(r)], r * count / ranks, (r + 1) * count / ranks, values);
      comm->sum(std::span<double>(&loss_sum, 1));
      detail::sum_gradients(store, *comm, reduce_buffer);
    }
    const double mean_loss = loss_sum / static_cast<double>(count);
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
    const double grad_norm = optim::global_grad_norm(store);
    if (!std::isfinite(grad_norm)) throw NonFiniteLossError(step, "gradient norm", detail::describe(grad_norm));
    const double lr = o.adam.lr * plan.factor(st.step, plan.max_seconds > 0 ? shared_elapsed() : elapsed());
    opt->set_learning_rate(lr);
    // The clip's rescale inside the update's read of the gradients (the same values as clip_grad_norm first).
    opt->step(store, o.clip_grad_norm > 0 ? optim::clip_scale<Scalar>(grad_norm, o.clip_grad_norm) : Scalar(1),
              optim::Optimizer<Scalar>::Gradients::zero);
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
      if (writes) save(last_checkpoint_path(o.run_dir));
      saved = true;
    } else if (o.checkpoint_every > 0 && st.step % o.checkpoint_every == 0) {
      if (writes) save(last_checkpoint_path(o.run_dir));
      saved = true;
    }
  }
  if (last_validated_step != st.step && st.step > first_step) run_validation("final");
  if (!saved && writes) save(last_checkpoint_path(o.run_dir));
  progress.finish();
  st.elapsed_seconds = elapsed();
  return result;
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_TRAIN_FIT(PREFIX, Scalar)                                                  \
  PREFIX template TrainResult fit<Scalar>(ad::ParameterStore<Scalar>&, Index, LossFunction<Scalar>, \
                                          const std::function<Metrics()>&, const TrainOptions&);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_TRAIN_FIT)

}  // namespace dyngraph::train
