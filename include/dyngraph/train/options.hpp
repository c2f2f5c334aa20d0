#pragma once
/// \file
/// Settings of train::fit (train/fit.hpp): bounds, batching, optimizer and schedule, checkpoints, logging and
/// progress. Value type; the defaults train with AdamW, a 5% warm-up then cosine to 0.05 x lr, and clipping at 1.

#include <cstdint>
#include <filesystem>
#include <iostream>
#include <memory>
#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

#include "dyngraph/optim/adam.hpp"
#include "dyngraph/train/communicator.hpp"
#include "dyngraph/train/progress.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph::train {

enum class OptimizerKind { adam, adamw };

struct TrainOptions {
  // ---- files: RUN_DIR/last.safetensors, RUN_DIR/best.safetensors, RUN_DIR/log.jsonl (empty: no files)
  std::filesystem::path run_dir;
  bool resume = false;  ///< continue from RUN_DIR/last.safetensors when it exists (else start fresh)

  // ---- bounds: the run stops at the first one reached (at least one must be set)
  std::int64_t epochs = 1;     ///< 0: no epoch bound
  std::int64_t max_steps = 0;  ///< 0: no step bound
  double max_minutes = 0;      ///< wall time of the whole run, summed over resumes; 0: none

  // ---- batches
  Index batch_size = 16;  ///< samples per step; an epoch's last batch may be smaller
  int threads = 1;        ///< parallel::DataParallel threads (results depend on the count)
  std::uint64_t seed = 1; ///< epoch orders and Sample::seed
  /// Several processes share each batch (train/communicator.hpp, e.g. distributed::MpiCommunicator); null: this
  /// process runs whole batches. batch_size stays the size of the whole step's batch.
  std::shared_ptr<Communicator> communicator;

  // ---- optimizer and schedule (train/lr_plan.hpp)
  OptimizerKind optimizer = OptimizerKind::adamw;
  optim::AdamOptions adam{.lr = 1e-3, .weight_decay = 0.01};
  double warmup_fraction = 0.05;
  std::int64_t max_warmup_steps = 100;
  double min_lr_factor = 0.05;
  double clip_grad_norm = 1.0;  ///< global L2 norm; 0: no clipping

  // ---- checkpoints and validation
  std::int64_t checkpoint_every = 0;  ///< also save last every this many steps (0: only after epochs)
  std::string best_metric;            ///< validation metric (lower is better) for best; empty: the first one
  nlohmann::json config = nlohmann::json::object();  ///< stored in every checkpoint's "config"

  // ---- output
  std::int64_t log_every = 1;  ///< a "step" log line every this many steps
  ProgressMode progress = ProgressMode::automatic;
  double progress_interval_seconds = 10;  ///< line mode: at most one line per interval
  std::ostream* progress_stream = &std::cerr;
};

}  // namespace dyngraph::train
