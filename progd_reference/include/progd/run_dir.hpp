#pragma once
/// \file
/// The folder a `progd train` run writes, and how `eval`, `predict` and `plot` read a trained model back from it.
///
///   RUN_DIR/config.json       the resolved progd::Config (progd::to_json), written once when the run starts
///   RUN_DIR/last.safetensors  checkpoint of the most recent save: weights, optimizer state and the trainer's
///                             state (dyngraph::io::save_checkpoint layout), written atomically
///   RUN_DIR/best.safetensors  the same for the epoch with the lowest validation minJointFDE so far
///   RUN_DIR/log.jsonl         one JSON object per line (training steps, epoch summaries with metrics)
///   RUN_DIR/train.json        the training options of `progd train` (data, split, batch, seed, bounds), so
///                             `progd train --resume RUN_DIR` needs no other option
///
/// A trained model is the config plus the best checkpoint (the last one when no validation ran yet).

#include <filesystem>
#include <memory>

#include "dyngraph/forecast/csv.hpp"
#include "dyngraph/util/error.hpp"
#include "progd/config.hpp"
#include "progd/predictor.hpp"

namespace progd {

struct RunDir {
  std::filesystem::path root;

  std::filesystem::path config_file() const { return root / "config.json"; }
  std::filesystem::path last_checkpoint() const { return root / "last.safetensors"; }
  std::filesystem::path best_checkpoint() const { return root / "best.safetensors"; }
  std::filesystem::path log_file() const { return root / "log.jsonl"; }
  std::filesystem::path train_options_file() const { return root / "train.json"; }

  /// True when `root` holds a config.json (a folder written by `progd train`).
  bool exists() const { return std::filesystem::is_regular_file(config_file()); }
};

/// The run's resolved configuration. Throws dyngraph::InputError naming the file when it is missing or invalid.
inline Config read_run_config(const RunDir& run) {
  if (!run.exists())
    throw dyngraph::InputError(run.root.string(), dyngraph::InputError::Location::none(), "config.json",
                               "not a training run folder (no config.json; `progd train --out DIR` writes one)");
  const std::filesystem::path file = run.config_file();
  return config_from_json_text(dyngraph::forecast::read_text_file(file), file.string());
}

/// The checkpoint that holds the run's trained weights: best.safetensors, else last.safetensors.
inline std::filesystem::path trained_weights(const RunDir& run) {
  if (std::filesystem::is_regular_file(run.best_checkpoint())) return run.best_checkpoint();
  if (std::filesystem::is_regular_file(run.last_checkpoint())) return run.last_checkpoint();
  throw dyngraph::InputError(run.root.string(), dyngraph::InputError::Location::none(), "best.safetensors",
                             "the run folder holds no checkpoint yet (neither best.safetensors nor last.safetensors)");
}

/// The trained model of a run folder as a forecast::Predictor.
inline std::unique_ptr<Predictor> load_trained_predictor(const RunDir& run) {
  return std::make_unique<Predictor>(read_run_config(run), trained_weights(run));
}

}  // namespace progd
