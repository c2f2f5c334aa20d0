// progd train: train ProgD on a data folder with dyngraph::train::fit, writing a run folder (progd/run_dir.hpp).
// Under mpirun (with dyngraph::mpi built: PROGD_WITH_MPI) the ranks share every batch (docs/training.md, "Training
// on several machines"): rank 0 settles the options and alone touches the run folder; every rank loads the data.
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/args.hpp"
#include "cli/command.hpp"
#include "cli/model_config.hpp"
#include "cli/models.hpp"
#include "dyngraph/forecast/csv.hpp"
#include "dyngraph/parallel/allocator.hpp"
#include "dyngraph/util/atomic_file.hpp"
#include "progd/config.hpp"
#include "progd/run_dir.hpp"
#include "progd/training.hpp"
#ifdef PROGD_WITH_MPI
#include "dyngraph/distributed.hpp"
#endif

namespace progd::cli::cmd_train {
namespace {

namespace fs = std::filesystem;
namespace fc = dyngraph::forecast;
using progd::cli::UsageError;

// The options that fix which samples a run visits: a resumed run must keep them.
constexpr const char* kFixedOnResume[] = {"data", "format", "val", "val-fraction", "batch", "seed"};

// `--resume` without a value (last argument, or followed by another option) means "the run of --out".
std::vector<std::string> with_resume_value(std::vector<std::string> argv) {
  for (std::size_t i = 0; i < argv.size(); ++i)
    if (argv[i] == "--resume" && (i + 1 == argv.size() || argv[i + 1].rfind("--", 0) == 0)) argv[i] = "--resume=";
  return argv;
}

fc::DatasetFormat format_from(const std::string& name) {
  if (name == "interaction") return fc::DatasetFormat::interaction;
  if (name == "av2") return fc::DatasetFormat::av2;
  throw UsageError("unknown --format '" + name + "', expected interaction or av2");
}

int train(const progd::cli::Args& args, const std::shared_ptr<dyngraph::train::Communicator>& comm);

#ifdef PROGD_WITH_MPI
// One write per message: every rank writes to the same stream, and a message written piece by piece interleaved
// with another rank's ("progd train: rank 0progd train: rank : error: 1: error: ...").
void print_rank_error(int rank, const std::string& message) {
  std::cerr << ("progd train: rank " + std::to_string(rank) + ": " + message + "\n") << std::flush;
}
#endif

int run(const std::vector<std::string>& argv_in) {
  progd::cli::Args args(
      "progd train --data DIR --config PRESET|FILE --out RUN_DIR [--resume [RUN_DIR]] [--threads N] [--epochs E]\n"
      "                   [--max-steps N] [--max-minutes M] [--batch B] [--val DIR | --val-fraction F]\n"
      "                   [--format interaction|av2] [--seed S] [--strict] [--cache DIR|none]",
      "Trains ProgD on the cases of DIR (INTERACTION layout: CSVs + maps/<location>.osm, as `progd generate`\n"
      "writes; or Argoverse 2 scenario folders) and writes RUN_DIR: config.json, train.json, last.safetensors,\n"
      "best.safetensors (lowest validation minJointFDE; AV2: minFDE), log.jsonl (docs/cli.md). The run stops at\n"
      "the first bound reached; the learning rate warms up, then follows a cosine to 0.05 x lr at that bound.\n"
      "Validation: the cases of --val, else a seed-determined held-out fraction of DIR. Preprocessed inputs are\n"
      "cached per data set. --resume continues RUN_DIR exactly where its last checkpoint left off.\n"
      "Under mpirun -np N every rank runs its share of each batch (--batch stays the whole step's size).");
  args.option("data", "training data folder (on --resume: the run's)", "")
      .option("config", "a preset (small, interaction, av2) or a JSON config file (on --resume: the run's)", "")
      .option("out", "run folder to create (refused if it holds another run)", "")
      .option("resume", "continue the run of RUN_DIR (or of --out when given without a value)", "")
      .option("epochs", "bound: epochs (0: none)", "10")
      .option("max-steps", "bound: optimizer steps (0: none)", "0")
      .option("max-minutes", "bound: wall-clock minutes over all resumes (0: none)", "0")
      .option("batch", "scenarios per step", "8")
      .option("val", "validation data folder (default: a held-out fraction of --data)", "")
      .option("val-fraction", "held-out fraction of --data when --val is not given", "0.1")
      .option("format", "interaction or av2", "interaction")
      .option("seed", "sample order and held-out split", "1")
      .option("cache", "folder of the preprocessing cache, or none", progd::default_cache_dir().string())
      .option("checkpoint-every", "also save last.safetensors every this many steps (0: after epochs only)", "50")
      .option("log-every", "a step line in log.jsonl every this many steps", "1")
      .number("collective-timeout", "under mpirun: seconds a rank may wait for the others before it ends the job "
              "(0: no limit)", {0, 1e9}, 600)
      .flag("strict", "a bad data file is an error (default: reported and skipped)");
  progd::cli::declare_threads_option(
      args, "worker threads per process (0: one per core); the weights depend on the count (docs/training.md)");
  if (!args.parse(with_resume_value(argv_in))) return 0;
#ifdef PROGD_WITH_MPI
  if (dyngraph::distributed::MpiSession::launched_by_mpi()) {
    const dyngraph::distributed::MpiSession session;
    if (session.size() > 1) {
      // An error on one rank would leave the others waiting: print it, then end every rank.
      try {
        const double timeout = args.get_double("collective-timeout");
        return train(args, std::make_shared<dyngraph::distributed::MpiCommunicator>(
                               MPI_COMM_WORLD, dyngraph::distributed::MpiOptions{.timeout_seconds = timeout}));
      } catch (const UsageError& e) {
        print_rank_error(session.rank(), std::string(e.what()) + " (see progd train --help)");
        session.abort(2);
      } catch (const std::exception& e) {
        print_rank_error(session.rank(), std::string("error: ") + e.what());
        session.abort(1);
      }
    }
    return train(args, nullptr);
  }
#endif
  return train(args, nullptr);
}

// The training options (the command line, over the run's train.json when resuming) and the model config, checked
// against the run folder. Throws UsageError for options the run refuses.
nlohmann::json settle_options(const progd::cli::Args& args, const progd::RunDir& run, bool resume, progd::Config& config) {
  nlohmann::json saved = nlohmann::json::object(), options = nlohmann::json::object();
  if (resume) {
    if (!run.exists()) throw UsageError("--resume: " + run.root.string() + " is not a training run (no config.json)");
    config = progd::read_run_config(run);
    if (!args.get("config").empty() &&
        progd::to_json(progd::cli::config_argument(args.get("config"))) != progd::to_json(config))
      throw UsageError("--config differs from the run's config.json; a resumed run keeps its config");
    saved = nlohmann::json::parse(fc::read_text_file(run.train_options_file()));
  } else {
    if (run.exists() || fs::exists(run.last_checkpoint()))
      throw UsageError(run.root.string() + " already holds a training run; use --resume to continue it or choose another --out");
    if (args.get("config").empty()) throw UsageError("missing --config PRESET|FILE");
    if (args.get("data").empty()) throw UsageError("missing --data DIR");
    config = progd::cli::config_argument(args.get("config"));
  }
  auto value = [&](const std::string& name) {
    if (args.has(name) || !saved.contains(name)) return args.get(name);
    return saved[name].get<std::string>();
  };
  auto as_given = [&](const std::string& name) {  // folders compare as absolute paths
    const std::string v = args.get(name);
    return (name == "data" || name == "val") && !v.empty() ? fs::absolute(v).lexically_normal().string() : v;
  };
  for (const char* name : kFixedOnResume)
    if (resume && args.has(name) && saved.contains(name) && as_given(name) != saved[name].get<std::string>())
      throw UsageError(std::string("--") + name + " differs from the run's (" + saved[name].get<std::string>() +
                       "); a resumed run keeps its data, split, batch and seed");
  for (const char* name : {"data", "format", "val", "val-fraction", "batch", "seed", "epochs", "max-steps", "max-minutes",
                           "cache", "checkpoint-every", "log-every"})
    options[name] = value(name);
  if (!resume) {
    options["data"] = as_given("data");
    options["val"] = as_given("val");
  }
  return options;
}

int train(const progd::cli::Args& args, const std::shared_ptr<dyngraph::train::Communicator>& comm) {
  const bool lead = comm == nullptr || comm->rank() == 0;  // rank 0: settles options, writes files, reports

  const bool resume = args.has("resume");
  std::string out = args.get("out");
  if (resume && !args.get("resume").empty()) {
    if (!out.empty() && fs::weakly_canonical(out) != fs::weakly_canonical(args.get("resume")))
      throw UsageError("--resume " + args.get("resume") + " and --out " + out + " name different runs");
    out = args.get("resume");
  }
  if (out.empty()) throw UsageError("missing --out RUN_DIR (or --resume RUN_DIR)");
  const progd::RunDir run{out};

  // Training options: the command line, over the run's train.json when resuming (rank 0 reads the run folder).
  nlohmann::json options = nlohmann::json::object();
  progd::Config config;
  if (lead) options = settle_options(args, run, resume, config);
  if (comm != nullptr) {  // rank 0's config and options on every rank
    std::string settled = lead ? nlohmann::json{{"config", progd::to_json(config)}, {"options", options}}.dump() : "";
    dyngraph::train::broadcast_string(*comm, settled);
    const nlohmann::json j = nlohmann::json::parse(settled);
    config = progd::config_from_json_text(j["config"].dump(), "the config of rank 0");
    options = j["options"];
  }
  auto number = [&](const std::string& name) {
    const std::string v = options[name].get<std::string>();
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0' || !(x >= 0)) throw UsageError("option --" + name + " expects a number >= 0, got '" + v + "'");
    return x;
  };
  auto integer = [&](const std::string& name) {
    const double x = number(name);
    if (x != std::floor(x)) throw UsageError("option --" + name + " expects an integer, got '" + options[name].get<std::string>() + "'");
    return static_cast<std::int64_t>(x);
  };

  dyngraph::parallel::keep_freed_memory_in_process();  // every step re-allocates the same temporaries
  const fc::DatasetFormat format = format_from(options["format"].get<std::string>());
  const auto threads = static_cast<long long>(progd::cli::thread_count(args));
  progd::TrainingDataOptions data_options;
  data_options.format = format;
  data_options.strict = args.flag_set("strict");
  const std::string cache = options["cache"].get<std::string>();
  data_options.cache_dir = cache == "none" ? fs::path() : fs::path(cache);
  data_options.threads = static_cast<int>(threads);
  if (!lead) data_options.messages = nullptr;  // every rank reads the same files: rank 0 speaks for them
  progd::PreprocessedData train_data = progd::load_training_data(options["data"].get<std::string>(), config, data_options);
  progd::PreprocessedData val_data;
  if (!options["val"].get<std::string>().empty()) {
    val_data = progd::load_training_data(options["val"].get<std::string>(), config, data_options);
  } else {
    auto [t, v] = progd::split_held_out(std::move(train_data), number("val-fraction"), static_cast<std::uint64_t>(integer("seed")));
    train_data = std::move(t);
    val_data = std::move(v);
    if (lead)
      std::cerr << "held out " << val_data.scenes.size() << " of " << val_data.scenes.size() + train_data.scenes.size()
                << " cases for validation (--val-fraction " << options["val-fraction"].get<std::string>() << ")\n";
  }

  if (!resume && lead) {
    dyngraph::write_file_atomically(run.config_file(), progd::to_json(config).dump(2) + "\n");
    dyngraph::write_file_atomically(run.train_options_file(), options.dump(2) + "\n");
  }
  dyngraph::train::TrainOptions loop;
  loop.run_dir = run.root;
  loop.resume = resume;
  loop.epochs = integer("epochs");
  loop.max_steps = integer("max-steps");
  loop.max_minutes = number("max-minutes");
  loop.batch_size = integer("batch");
  loop.threads = static_cast<int>(threads);
  loop.seed = static_cast<std::uint64_t>(integer("seed"));
  loop.checkpoint_every = integer("checkpoint-every");
  loop.log_every = std::max<std::int64_t>(1, integer("log-every"));
  loop.config = progd::to_json(config);
  loop.communicator = comm;
  if (loop.batch_size < 1) throw UsageError("--batch must be >= 1");

  progd::Predictor predictor(config);
  const std::string best = progd::best_metric_name(format);
  dyngraph::train::Metrics cv;
  if (lead) {
    std::cerr << "ProgD (" << config.preset << ", " << predictor.parameters().scalar_count() << " parameters): "
              << train_data.scenes.size() << " training cases, " << val_data.scenes.size() << " validation cases, batch "
              << loop.batch_size << ", " << threads << " thread(s)";
    if (comm != nullptr) std::cerr << " in each of " << comm->size() << " ranks";
    std::cerr << "\n";
    cv = progd::constant_velocity_metrics(val_data, format);
    std::cerr << "constant-velocity baseline on the validation cases: " << best << " " << cv.at(best) << "\n";
  }
  const dyngraph::train::TrainResult r = progd::train_progd(predictor, train_data, val_data, format, loop);
  if (!lead) return 0;
  std::cout << "trained " << r.state.step << " steps (" << r.state.epoch << " full epochs, stopped by " << r.stop_reason
            << ") in " << run.root.string() << "\n";
  if (r.state.best_value)
    std::cout << "best " << best << " " << *r.state.best_value << " m at step " << r.state.best_step
              << " (constant velocity: " << cv.at(best) << " m)\n";
  return 0;
}

const progd::cli::Registration reg{{"train", "train ProgD on a data folder (run folder with checkpoints and log)", run}};

}  // namespace
}  // namespace progd::cli::cmd_train
