#pragma once
/// \file
/// Where a run of train::fit stands, stored in the "trainer" metadata of every checkpoint so that a resumed run
/// continues exactly: the next step visits the same samples (epoch order recomputed from seed and epoch,
/// position in it) with the same learning rate (planned steps and warm-up kept) and the same best value.

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph::train {

struct TrainerState {
  std::uint64_t seed = 0;
  std::int64_t epoch = 0;        ///< 0-based epoch in progress
  Index position = 0;            ///< samples of this epoch's order already consumed
  std::int64_t step = 0;         ///< completed optimizer steps
  std::int64_t planned_steps = 0, warmup_steps = 1;
  double elapsed_seconds = 0;    ///< wall time of the run so far (all segments)
  Index num_samples = 0, batch_size = 0;
  int threads = 1;
  int ranks = 1;                 ///< processes sharing each batch (train::Communicator); 1 without one
  std::string best_metric;
  std::optional<double> best_value;  ///< lowest validation value so far
  std::int64_t best_step = -1;

  nlohmann::json to_json() const;

  /// Reads what to_json wrote; throws InputError naming `source` and the key otherwise.
  static TrainerState from_json(const nlohmann::json& j, const std::string& source);
};

#if DYNGRAPH_FUNCTION_BODIES
DYNGRAPH_DECL nlohmann::json TrainerState::to_json() const {
  return {{"version", 1},
          {"seed", seed},
          {"epoch", epoch},
          {"position", position},
          {"step", step},
          {"planned_steps", planned_steps},
          {"warmup_steps", warmup_steps},
          {"elapsed_seconds", elapsed_seconds},
          {"num_samples", num_samples},
          {"batch_size", batch_size},
          {"threads", threads},
          {"ranks", ranks},
          {"best_metric", best_metric},
          {"best_value", best_value ? nlohmann::json(*best_value) : nlohmann::json()},
          {"best_step", best_step}};
}
#endif

#if DYNGRAPH_FUNCTION_BODIES
DYNGRAPH_DECL TrainerState TrainerState::from_json(const nlohmann::json& j, const std::string& source) {
  auto need = [&](const char* key) -> const nlohmann::json& {
    if (!j.is_object() || !j.contains(key) || j[key].is_null())
      throw InputError(source, InputError::Location::none(), std::string("trainer.") + key,
                       "missing from the checkpoint's trainer state");
    return j[key];
  };
  TrainerState s;
  try {
    if (need("version").get<int>() != 1)
      throw InputError(source, InputError::Location::none(), "trainer.version", "expected 1");
    s.seed = need("seed").get<std::uint64_t>();
    s.epoch = need("epoch").get<std::int64_t>();
    s.position = need("position").get<Index>();
    s.step = need("step").get<std::int64_t>();
    s.planned_steps = need("planned_steps").get<std::int64_t>();
    s.warmup_steps = need("warmup_steps").get<std::int64_t>();
    s.elapsed_seconds = need("elapsed_seconds").get<double>();
    s.num_samples = need("num_samples").get<Index>();
    s.batch_size = need("batch_size").get<Index>();
    s.threads = need("threads").get<int>();
    if (j.contains("ranks")) s.ranks = need("ranks").get<int>();  // absent in checkpoints of one-process runs before it
    s.best_metric = need("best_metric").get<std::string>();
    if (j.contains("best_value") && !j["best_value"].is_null()) s.best_value = j["best_value"].get<double>();
    s.best_step = need("best_step").get<std::int64_t>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(source, InputError::Location::none(), "trainer", std::string("malformed state: ") + e.what());
  }
  return s;
}
#endif

}  // namespace dyngraph::train
