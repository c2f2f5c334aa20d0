// The parts of cli/models.hpp that build ProgD (the only translation unit of the command that compiles the model).
#include "cli/models.hpp"

#include "cli/model_config.hpp"

#include <iostream>

#include "dyngraph/forecast/baselines.hpp"
#include "dyngraph/forecast/scene_frame.hpp"
#include "dyngraph/mp/progressive.hpp"
#include "progd/config.hpp"
#include "progd/predictor.hpp"
#include "progd/run_dir.hpp"
#include "progd/schema.hpp"

namespace progd::cli {

namespace {

std::unique_ptr<progd::Predictor> load_run(const std::filesystem::path& run_dir) {
  const RunDir run{run_dir};
  if (!std::filesystem::is_directory(run_dir))
    throw UsageError("unknown --model '" + run_dir.string() + "', expected cv, kinematic, progd or a training run folder");
  if (!run.exists())
    throw UsageError("--model " + run_dir.string() +
                     " is not a training run folder (no config.json; `progd train --out DIR` writes one)");
  return load_trained_predictor(run);
}

}  // namespace

std::unique_ptr<dyngraph::forecast::Predictor> load_run_model(const std::filesystem::path& run_dir) {
  return load_run(run_dir);
}

std::unique_ptr<dyngraph::forecast::Predictor> make_predictor(const Args& args) {
  using namespace dyngraph::forecast;
  const std::string model = args.get("model");
  if (model == "cv") return std::make_unique<ConstantVelocityPredictor>();
  if (model == "kinematic") {
    KinematicOptions options;
    options.hypotheses.resize(static_cast<std::size_t>(args.get_int("modes")));
    return std::make_unique<KinematicPredictor>(options);
  }
  if (model != "progd") return load_run(model);
  const progd::Config config = config_argument(args.get("config"));
  const std::string weights = args.get("weights");
  if (!weights.empty()) return std::make_unique<progd::Predictor>(config, weights);
  std::cerr << "progd: no --weights given: ProgD runs with freshly initialised (untrained) weights\n";
  return std::make_unique<progd::Predictor>(config);
}

CaseForecast forecast_case(const std::filesystem::path& run_dir, const dyngraph::forecast::Scenario& scenario,
                           bool with_snapshots, dyngraph::Index mode) {
  using namespace dyngraph::forecast;
  const std::unique_ptr<progd::Predictor> model = load_run(run_dir);
  if (mode < 0 || mode >= model->config().modes)
    throw UsageError("--graph-mode " + std::to_string(mode + 1) + ": the model has " +
                     std::to_string(model->config().modes) + " mode(s)");
  progd::Forecast forecast = std::move(model->predict_batch({&scenario, 1}, with_snapshots).front());
  CaseForecast out{std::move(forecast.prediction), {}};
  if (!with_snapshots) return out;
  if (forecast.snapshots.empty())
    throw dyngraph::Error(run_dir.string() + ": the model's decoder builds no graphs (decoder.graphs = none)");
  // The decoder works in the scene frame; the figures are drawn in the data set's frame, over the map.
  const SceneFrame back = model->scene_inputs(scenario).frame.inverse();
  out.snapshots = plot::snapshot_views<progd::AgentToAgent, progd::LaneToAgent>(
      forecast.snapshots[static_cast<std::size_t>(mode)], [&](const auto& s) {
        return dyngraph::mp::progressive_snapshot_name(s.index()) + "  (mode " + std::to_string(mode + 1) + ")";
      });
  for (plot::GraphSnapshotView& v : out.snapshots)
    for (Coordinates* c : {&v.agent_positions, &v.lane_positions})
      for (dyngraph::Index r = 0; r < c->rows(); ++r) {
        const Eigen::Vector2d q = back.point({(*c)(r, 0), (*c)(r, 1)});
        c->row(r) << q.x(), q.y();
      }
  return out;
}

}  // namespace progd::cli
