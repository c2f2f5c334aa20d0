#pragma once
/// \file
/// Forecasts as bytes, to pass them between processes of one job (train_progd over a train::Communicator: each
/// rank forecasts its part of the validation cases, and every rank scores all of them). Native byte order and
/// exact values (no text); only for processes of the same build, never for files.

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "dyngraph/forecast/prediction.hpp"
#include "dyngraph/util/error.hpp"
#include "progd/compiled_functions.hpp"

namespace progd {

/// `predictions` appended to `out`.
PROGD_DECL void append_prediction_bytes(const std::vector<dyngraph::forecast::Prediction>& predictions, std::string& out)
#if PROGD_FUNCTION_BODIES
{
  auto put = [&](const void* p, std::size_t n) { out.append(static_cast<const char*>(p), n); };
  auto put_size = [&](std::size_t n) {
    const std::uint64_t v = n;
    put(&v, sizeof v);
  };
  for (const dyngraph::forecast::Prediction& p : predictions) {
    put_size(p.scenario_id.size());
    put(p.scenario_id.data(), p.scenario_id.size());
    put_size(p.agents.size());
    put(p.agents.data(), p.agents.size() * sizeof(dyngraph::Index));
    const std::int64_t k = p.num_modes, t = p.num_steps;
    put(&k, sizeof k);
    put(&t, sizeof t);
    put_size(static_cast<std::size_t>(p.positions.rows()));
    put(p.positions.data(), static_cast<std::size_t>(p.positions.size()) * sizeof(double));
    put_size(static_cast<std::size_t>(p.yaw.size()));
    put(p.yaw.data(), static_cast<std::size_t>(p.yaw.size()) * sizeof(double));
    put_size(static_cast<std::size_t>(p.probabilities.size()));
    put(p.probabilities.data(), static_cast<std::size_t>(p.probabilities.size()) * sizeof(double));
  }
}
#else
;
#endif

/// Every prediction append_prediction_bytes wrote into `bytes`, appended to `out` in order. Throws dyngraph::Error
/// if the bytes end early.
PROGD_DECL void read_prediction_bytes(const std::string& bytes, std::vector<dyngraph::forecast::Prediction>& out)
#if PROGD_FUNCTION_BODIES
{
  std::size_t at = 0;
  auto get = [&](void* p, std::size_t n) {
    if (n > bytes.size() - at) throw dyngraph::Error("read_prediction_bytes: the bytes end inside a prediction");
    if (n > 0) std::memcpy(p, bytes.data() + at, n);
    at += n;
  };
  auto get_size = [&] {
    std::uint64_t v = 0;
    get(&v, sizeof v);
    return static_cast<std::size_t>(v);
  };
  while (at < bytes.size()) {
    dyngraph::forecast::Prediction p;
    p.scenario_id.resize(get_size());
    get(p.scenario_id.data(), p.scenario_id.size());
    p.agents.resize(get_size());
    get(p.agents.data(), p.agents.size() * sizeof(dyngraph::Index));
    std::int64_t k = 0, t = 0;
    get(&k, sizeof k);
    get(&t, sizeof t);
    p.num_modes = k;
    p.num_steps = t;
    p.positions.resize(static_cast<dyngraph::Index>(get_size()), 2);
    get(p.positions.data(), static_cast<std::size_t>(p.positions.size()) * sizeof(double));
    p.yaw.resize(static_cast<dyngraph::Index>(get_size()));
    get(p.yaw.data(), static_cast<std::size_t>(p.yaw.size()) * sizeof(double));
    p.probabilities.resize(static_cast<dyngraph::Index>(get_size()));
    get(p.probabilities.data(), static_cast<std::size_t>(p.probabilities.size()) * sizeof(double));
    out.push_back(std::move(p));
  }
}
#else
;
#endif

}  // namespace progd
