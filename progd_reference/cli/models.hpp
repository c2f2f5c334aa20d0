#pragma once
// The `--model` option of predict, eval and plot, and running a model over many cases.
//   --model cv | kinematic | progd | RUN_DIR
// cv and kinematic are the library's baselines (--modes K for kinematic); progd is the ProgD model with the
// weights of --weights (untrained without it) and the settings of --config; RUN_DIR is a folder written by
// `progd train` (progd/run_dir.hpp): its config and best (else last) checkpoint.
// The functions that build ProgD are defined in models.cpp, the one translation unit of the command that
// compiles the model.
#include <algorithm>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "cli/args.hpp"
#include "dyngraph/forecast/baselines/predictor.hpp"
#include "dyngraph/forecast/plot/dynamic_graph_figure.hpp"

namespace progd::cli {

/// Declares --model, --modes, --config and --weights on `args`.
inline void declare_model_options(Args& args) {
  args.option("model", "cv (constant velocity, 1 mode), kinematic (joint speed/yaw-rate hypotheses), progd, or a "
                       "training run folder (written by progd train)")
      .integer("modes", "number of kinematic modes", {1, 6}, 6)
      .option("config", "--model progd: a preset (interaction, av2, small) or a JSON config file (docs/progd.md)",
              "small")
      .option("weights", "--model progd: a safetensors checkpoint of the model's parameters", "");
}

/// Declares --threads on `args` (0: one per core, see thread_count); `help` says what runs in parallel.
inline void declare_threads_option(
    Args& args, const std::string& help = "cases predicted in parallel (0: one per core); results do not depend on it",
    long long default_value = 0) {
  args.integer("threads", help, {0, 256}, default_value);
}

/// True if the model of --model reads lane maps (ProgD, trained or not; the baselines do not).
inline bool model_uses_maps(const std::string& model) { return model != "cv" && model != "kinematic"; }

/// The model the options declared by declare_model_options name. Throws UsageError for a --model that is none
/// of the names and not a training run folder.
std::unique_ptr<dyngraph::forecast::Predictor> make_predictor(const Args& args);

/// The trained ProgD model of a run folder (thread safe predict). Throws UsageError naming --model if the path is
/// not a run folder, InputError naming the file for a bad config or checkpoint.
std::unique_ptr<dyngraph::forecast::Predictor> load_run_model(const std::filesystem::path& run_dir);

/// One case forecast by a run's model, with the decoder's snapshots G_1, G'_1, ... of mode `mode` (0-based, most
/// likely first) as figure views in the data set's frame, titled "G1  (mode m)" etc.
struct CaseForecast {
  dyngraph::forecast::Prediction prediction;
  std::vector<dyngraph::forecast::plot::GraphSnapshotView> snapshots;  ///< empty unless asked for
};
/// Throws UsageError if `mode` is not a mode of the model.
CaseForecast forecast_case(const std::filesystem::path& run_dir, const dyngraph::forecast::Scenario& scenario,
                           bool with_snapshots, dyngraph::Index mode);

/// The thread count of --threads (0: one per core).
inline unsigned thread_count(const Args& args) {
  const long long n = args.get_int("threads");
  return n > 0 ? static_cast<unsigned>(n) : std::max(1u, std::thread::hardware_concurrency());
}

}  // namespace progd::cli
