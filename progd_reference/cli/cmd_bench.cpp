// progd bench: times ProgD inference (or a training step) on a synthetic scene of a chosen size and writes the
// figures as JSON, so they can be checked from outside (bench/peer/progd_vs_torch.py runs it beside PyTorch).
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <ctime>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "cli/args.hpp"
#include "cli/bench_scene.hpp"
#include "cli/command.hpp"
#include "cli/model_config.hpp"
#include "cli/models.hpp"
#include "cli/model_flops.hpp"
#include "dyngraph/io/checkpoint.hpp"
#include "dyngraph/parallel/allocator.hpp"
#include "dyngraph/parallel/intra_op.hpp"
#include "dyngraph/util/atomic_file.hpp"
#include "progd/batch_tensors.hpp"

namespace progd::cli::cmd_bench {
namespace {

namespace fc = dyngraph::forecast;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// CPU time of the whole process so far, ms (every thread): on a shared machine a pass's CPU time is the figure
// the other processes disturb least.
double process_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

// Single-thread GFLOP/s of a rows x d times d x d product (the machine's ceiling for the model's GEMMs).
double gemm_gflops(dyngraph::Index rows, dyngraph::Index d) {
  const dyngraph::RowMatrix<float> a = dyngraph::RowMatrix<float>::Random(rows, d), w = dyngraph::RowMatrix<float>::Random(d, d);
  dyngraph::RowMatrix<float> y(rows, d);
  double best = 1e30;
  for (int r = 0; r < 7; ++r) {
    const auto start = Clock::now();
    for (int i = 0; i < 20; ++i) y.noalias() = a * w.transpose();
    best = std::min(best, ms_since(start) / 20);
  }
  return 2.0 * static_cast<double>(rows * d * d) / (best * 1e6);
}

int run(const std::vector<std::string>& argv) {
  progd::cli::Args args("progd bench [--preset PRESET|FILE] [--agents N] [--interesting n] [--lanes L] [--threads T]\n"
                        "                   [--scenes S] [--repeat R] [--train] [--weights FILE] [--json FILE]\n"
                        "                   [--export-inputs FILE] [--save-weights FILE]",
                        "Times ProgD on a synthetic straight-road scene of N agents (n to predict) and L lane nodes:\n"
                        "the median, min and max of R passes after one warm-up, per scenario. --threads T runs one\n"
                        "scene on T threads (latency: intra-op threading of its large operations); --scenes S instead\n"
                        "runs S copies of the scene at once, one thread each (throughput: the time per round divided\n"
                        "by S). Writes {\"median_ms\", \"min_ms\", \"max_ms\", \"median_cpu_ms\" (process CPU time\n"
                        "per scenario), \"gflop\", \"gflops\", \"gemm_gflops\", \"threads\", \"scenes\"}.");
  args.option("preset", "a preset (interaction, av2, small) or a JSON config file", "interaction")
      .option("agents", "agents in the scene", "15")
      .option("interesting", "agents to predict", "6")
      .option("lanes", "lane nodes", "400")
      .integer("scenes", "copies of the scene run at once, one thread each (throughput; needs --threads 1)",
               {1, 256}, 1)
      .option("repeat", "timed passes", "20")
      .option("weights", "a safetensors checkpoint (default: freshly initialised weights)", "")
      .option("json", "write the figures here", "")
      .option("export-inputs", "also write the scene's model inputs (progd/batch_tensors.hpp)", "")
      .option("save-weights", "also write the weights used as a checkpoint", "")
      .flag("train", "time a training step (forward, loss, backward) instead of inference");
  progd::cli::declare_threads_option(args, "threads for one scene (intra-op; 0: one per core)", 1);
  if (!args.parse(argv)) return 0;
  const progd::Config config = progd::cli::config_argument(args.get("preset"));
  const auto threads = static_cast<long long>(progd::cli::thread_count(args));
  const long long scenes = args.get_int("scenes");
  if (scenes > 1 && threads > 1) throw progd::cli::UsageError("--scenes S > 1 runs one thread per scene: use --threads 1");
  const long long repeat = args.get_int("repeat");
  if (repeat < 1) throw progd::cli::UsageError("--repeat must be >= 1");
  dyngraph::parallel::keep_freed_memory_in_process();
  dyngraph::parallel::set_intra_op_threads(static_cast<int>(threads));
  const fc::Scenario scenario =
      progd::cli::bench_scenario(args.get_int("agents"), args.get_int("interesting"), args.get_int("lanes"));
  fc::LaneGraphCache cache;
  const progd::SceneBatch<float> batch = progd::make_scene_batch<float>(
      {fc::make_scene_inputs(scenario, cache, {config.observed_steps, config.future_steps, config.candidates})}, config);
  dyngraph::ad::ParameterStore<float> store;
  const progd::Model<float> model(store, config);
  if (!args.get("weights").empty()) dyngraph::io::load_checkpoint<float>(args.get("weights"), store, nullptr);
  if (!args.get("export-inputs").empty())
    dyngraph::io::save_safetensors(args.get("export-inputs"), progd::batch_tensors(batch, config));
  if (!args.get("save-weights").empty())
    dyngraph::io::save_checkpoint<float>(args.get("save-weights"), store, nullptr, {.config = progd::to_json(config)});
  const bool train = args.flag_set("train");

  double flops = 0;
  {
    dyngraph::ad::Tape<float> tape;
    dyngraph::ad::NoGradGuard<float> no_grad(tape);
    flops = progd::cli::forward_flops(config, batch, model.forward(tape, batch, {.record_snapshots = true}).snapshots);
  }
  auto pass = [&] {
    dyngraph::ad::Tape<float> tape;
    if (train) {
      tape.backward(model.loss(batch, model.forward(tape, batch)).total);
      return;
    }
    dyngraph::ad::NoGradGuard<float> no_grad(tape);
    (void)model.forward(tape, batch);
  };
  std::vector<double> times, cpu_times;
  for (long long r = 0; r <= repeat; ++r) {
    const auto start = Clock::now();
    const double cpu_start = process_cpu_ms();
    std::vector<std::thread> workers;
    for (long long s = 1; s < scenes; ++s) workers.emplace_back(pass);
    pass();
    for (auto& w : workers) w.join();
    if (r == 0) continue;  // r = 0 warms up
    times.push_back(ms_since(start) / static_cast<double>(scenes));
    cpu_times.push_back((process_cpu_ms() - cpu_start) / static_cast<double>(scenes));
  }
  std::sort(times.begin(), times.end());
  std::sort(cpu_times.begin(), cpu_times.end());
  const double median = times[times.size() / 2], gflop = flops * 1e-9 * (train ? 3.0 : 1.0);
  char json[512];
  std::snprintf(json, sizeof json,
                "{\"median_ms\": %.4f, \"min_ms\": %.4f, \"max_ms\": %.4f, \"median_cpu_ms\": %.4f, \"gflop\": %.5f, "
                "\"gflops\": %.2f, \"gemm_gflops\": %.2f, \"threads\": %lld, \"scenes\": %lld, \"train\": %s, \"agents\": %lld, "
                "\"targets\": %lld, \"lane_nodes\": %lld}",
                median, times.front(), times.back(), cpu_times[cpu_times.size() / 2], gflop,
                gflop / (median * 1e-3),
                gemm_gflops(std::max<dyngraph::Index>(batch.num_lanes(), 64), config.hidden), threads, scenes,
                train ? "true" : "false", static_cast<long long>(batch.num_agents()),
                static_cast<long long>(batch.num_targets()), static_cast<long long>(batch.num_lanes()));
  std::cout << json << "\n";
  if (!args.get("json").empty()) dyngraph::write_file_atomically(args.get("json"), std::string(json) + "\n");
  return 0;
}

const progd::cli::Registration reg{{"bench", "time ProgD on a synthetic scene of a chosen size (JSON figures)", run}};

}  // namespace
}  // namespace progd::cli::cmd_bench
