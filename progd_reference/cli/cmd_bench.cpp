// progd bench: times ProgD inference (or a training step) on a synthetic scene of a chosen size and writes the
// figures as JSON, so they can be checked from outside (bench/peer/progd_vs_torch.py runs it beside PyTorch).
#include <Eigen/Core>
#include <algorithm>
#include <array>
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
#include "dyngraph/optim/adam.hpp"
#include "dyngraph/optim/clip.hpp"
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

// The median of a non-empty sample (the upper one of an even count).
double median_of(std::vector<double> values) {
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2), values.end());
  return values[values.size() / 2];
}

// What computes the matrix products: DYNGRAPH_EIGEN_BLAS builds hand them to OpenBLAS.
#ifdef EIGEN_USE_BLAS
constexpr const char* products_backend = "OpenBLAS";
#else
constexpr const char* products_backend = "Eigen";
#endif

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
                        "per scenario), \"gflop\", \"gflops\", \"gemm_gflops\", \"products\" (Eigen or OpenBLAS, as built),\n"
                        "\"threads\", \"scenes\", \"phases\" (--train: median wall / CPU ms of forward + loss,\n"
                        "backward, update), \"edges\" (per relation of the lane, polyline and fusion graphs and of the\n"
                        "decoder's snapshots, summed)}.");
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
      .flag("train", "time a training step (forward, loss, backward, gradient-norm clip, AdamW step) instead of inference");
  progd::cli::declare_threads_option(args, "threads for one scene (intra-op; 0: one per core)", 1);
  if (!args.parse(argv)) return 0;
  const progd::Config config = progd::cli::config_argument(args.get("preset"));
  const auto threads = static_cast<long long>(progd::cli::thread_count(args));
  const long long scenes = args.get_int("scenes");
  if (scenes > 1 && threads > 1) throw progd::cli::UsageError("--scenes S > 1 runs one thread per scene: use --threads 1");
  if (scenes > 1 && args.flag_set("train"))
    throw progd::cli::UsageError("--train times the training step of one scene (its optimizer updates the weights): use --scenes 1");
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
  std::string edges;
  {
    dyngraph::ad::Tape<float> tape;
    dyngraph::ad::NoGradGuard<float> no_grad(tape);
    const auto snapshots = model.forward(tape, batch, {.record_snapshots = true}).snapshots;
    flops = progd::cli::forward_flops(config, batch, snapshots);
    edges = progd::cli::edge_counts_json(batch, snapshots);
  }
  // A training step as progd train takes one (train/fit.hpp): forward and loss, backward, the gradient-norm clip
  // and an AdamW step with the config's optimizer settings that zeroes the gradients it read; the wall and CPU
  // time of its three phases (forward + loss, backward, clip + AdamW) are kept per pass.
  dyngraph::optim::AdamW<float> optimizer(
      {.lr = config.optimizer.learning_rate, .weight_decay = config.optimizer.weight_decay});
  std::array<std::vector<double>, 3> phase_ms, phase_cpu_ms;
  auto training_step = [&] {
    std::array<Clock::time_point, 4> wall;  // start, loss, backward done, stepped
    std::array<double, 4> cpu{};
    const auto mark = [&](std::size_t i) { wall[i] = Clock::now(), cpu[i] = process_cpu_ms(); };
    const auto wall_ms = [&](std::size_t from, std::size_t to) {
      return std::chrono::duration<double, std::milli>(wall[to] - wall[from]).count();
    };
    dyngraph::ad::Tape<float> tape;
    mark(0);
    const dyngraph::ad::Var<float> loss = model.loss(batch, model.forward(tape, batch)).total;
    mark(1);
    tape.backward(loss);
    mark(2);
    // The clip's rescale folded into the AdamW step's read of the gradients, as train::fit does.
    const float clip = config.optimizer.clip_grad_norm > 0
                           ? dyngraph::optim::clip_scale<float>(dyngraph::optim::global_grad_norm(store),
                                                                config.optimizer.clip_grad_norm)
                           : 1.0f;
    optimizer.step(store, clip, dyngraph::optim::Optimizer<float>::Gradients::zero);
    mark(3);
    for (std::size_t phase = 0; phase < 3; ++phase) {
      phase_ms[phase].push_back(wall_ms(phase, phase + 1));
      phase_cpu_ms[phase].push_back(cpu[phase + 1] - cpu[phase]);
    }
  };
  if (train) store.zero_grad();
  auto pass = [&] {
    if (train) return training_step();
    dyngraph::ad::Tape<float> tape;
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
    if (r == 0) {  // r = 0 warms up
      for (auto& p : phase_ms) p.clear();
      for (auto& p : phase_cpu_ms) p.clear();
      continue;
    }
    times.push_back(ms_since(start) / static_cast<double>(scenes));
    cpu_times.push_back((process_cpu_ms() - cpu_start) / static_cast<double>(scenes));
  }
  const double median = median_of(times), gflop = flops * 1e-9 * (train ? 3.0 : 1.0);
  std::string phases = "null";
  if (train) {
    char buffer[256];
    std::snprintf(buffer, sizeof buffer,
                  "{\"forward_ms\": %.4f, \"backward_ms\": %.4f, \"update_ms\": %.4f, \"forward_cpu_ms\": %.4f, "
                  "\"backward_cpu_ms\": %.4f, \"update_cpu_ms\": %.4f}",
                  median_of(phase_ms[0]), median_of(phase_ms[1]), median_of(phase_ms[2]), median_of(phase_cpu_ms[0]),
                  median_of(phase_cpu_ms[1]), median_of(phase_cpu_ms[2]));
    phases = buffer;
  }
  char figures[512];
  std::snprintf(figures, sizeof figures,
                "{\"median_ms\": %.4f, \"min_ms\": %.4f, \"max_ms\": %.4f, \"median_cpu_ms\": %.4f, \"gflop\": %.5f, "
                "\"gflops\": %.2f, \"gemm_gflops\": %.2f, \"products\": \"%s\", \"threads\": %lld, \"scenes\": %lld, \"train\": %s, \"agents\": %lld, "
                "\"targets\": %lld, \"lane_nodes\": %lld, \"phases\": ",
                median, *std::min_element(times.begin(), times.end()), *std::max_element(times.begin(), times.end()),
                median_of(cpu_times), gflop,
                gflop / (median * 1e-3),
                gemm_gflops(std::max<dyngraph::Index>(batch.num_lanes(), 64), config.hidden), products_backend, threads,
                scenes,
                train ? "true" : "false", static_cast<long long>(batch.num_agents()),
                static_cast<long long>(batch.num_targets()), static_cast<long long>(batch.num_lanes()));
  const std::string json = figures + phases + ", \"edges\": " + edges + "}\n";
  std::cout << json;
  if (!args.get("json").empty()) dyngraph::write_file_atomically(args.get("json"), json);
  return 0;
}

const progd::cli::Registration reg{{"bench", "time ProgD on a synthetic scene of a chosen size (JSON figures)", run}};

}  // namespace
}  // namespace progd::cli::cmd_bench
