#pragma once
/// \file
/// Training checkpoints: a model's parameters, its optimizer's state and metadata in ONE safetensors file.
///
/// Layout (loadable from Python as a plain safetensors state dict):
///   tensor "<parameter name>"                      every parameter of the store, dtype of Scalar
///   tensor "optimizer/<parameter name>/<buffer>"   optimizer buffers (e.g. exp_avg), dtype of Scalar
///   tensor "optimizer/<parameter name>/step"       per-parameter update count, I64 scalar
///   __metadata__: "format" = "dyngraph-checkpoint-1", "config" (JSON text), "step", "epoch",
///                 "optimizer" (kind, or "" without one), "optimizer.lr", "optimizer.steps", and "trainer"
///                 (JSON: the training loop's resume state, train/trainer_state.hpp) when it is not null
///
/// Saving is atomic (write_file_atomically: temporary file, fsync, rename), so a crash leaves the previous
/// checkpoint intact. Loading validates everything (names, shapes, dtypes, optimizer kind) before it assigns
/// anything: on error the store and optimizer are unchanged. Numbers are stored exactly (no text round trip
/// of tensor data; the learning rate is written with 17 significant digits), so save -> load -> continue
/// reproduces uninterrupted training bit for bit.

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "dyngraph/autodiff/parameter.hpp"
#include "dyngraph/io/safetensors.hpp"
#include "dyngraph/optim/optimizer.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"
#include "dyngraph/util/json_input.hpp"

namespace dyngraph::io {

/// What a checkpoint records besides tensors.
struct CheckpointInfo {
  nlohmann::json config = nlohmann::json::object();  ///< the model / training configuration
  std::int64_t step = 0;                             ///< global training step
  std::int64_t epoch = 0;
  nlohmann::json trainer = nullptr;                  ///< resume state of a training loop; null: none
};

namespace detail {

inline constexpr const char* checkpoint_format = "dyngraph-checkpoint-1";
inline constexpr const char* optimizer_prefix = "optimizer/";

[[noreturn]] inline void checkpoint_error(const TensorFile& f, const std::string& field, const std::string& problem) {
  throw InputError(f.source, InputError::Location::none(), field, problem);
}

inline std::int64_t parse_int_meta(const TensorFile& f, const std::string& key) {
  const std::string& v = f.meta(key);
  std::size_t used = 0;
  long long x = 0;
  try {
    x = std::stoll(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != v.size())
    throw InputError(f.source, InputError::Location::none(), "__metadata__ '" + key + "'",
                     "expected an integer, got '" + v + "'");
  return x;
}

inline double parse_double_meta(const TensorFile& f, const std::string& key) {
  const std::string& v = f.meta(key);
  std::size_t used = 0;
  double x = 0;
  try {
    x = std::stod(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != v.size())
    throw InputError(f.source, InputError::Location::none(), "__metadata__ '" + key + "'",
                     "expected a number, got '" + v + "'");
  return x;
}

}  // namespace detail

/// Writes parameters, optimizer state (if `optimizer` is non-null) and `info` to `path` atomically.
/// Throws dyngraph::Error on I/O failure.
template <class Scalar>
void save_checkpoint(const std::filesystem::path& path, const ad::ParameterStore<Scalar>& store,
                     const optim::Optimizer<Scalar>* optimizer, const CheckpointInfo& info) {
  TensorFile f;
  for (const ad::Parameter<Scalar>& p : store) f.tensors[p.name] = Tensor::from_matrix(p.value);
  f.metadata["format"] = detail::checkpoint_format;
  f.metadata["config"] = info.config.dump();
  f.metadata["step"] = std::to_string(info.step);
  f.metadata["epoch"] = std::to_string(info.epoch);
  if (!info.trainer.is_null()) f.metadata["trainer"] = info.trainer.dump();
  f.metadata["optimizer"] = optimizer != nullptr ? std::string(optimizer->kind()) : std::string();
  if (optimizer != nullptr) {
    char lr[32];
    std::snprintf(lr, sizeof lr, "%.17g", optimizer->learning_rate());
    f.metadata["optimizer.lr"] = lr;
    f.metadata["optimizer.steps"] = std::to_string(optimizer->steps());
    for (const auto& [name, s] : optimizer->state()) {
      const std::string prefix = detail::optimizer_prefix + name + "/";
      f.tensors[prefix + "step"] = Tensor::from_values<std::int64_t>({}, std::vector<std::int64_t>{s.step});
      for (const auto& [buf, m] : s.buffers) f.tensors[prefix + buf] = Tensor::from_matrix(m);
    }
  }
  save_safetensors(path, f);
}

/// Loads a checkpoint already decoded from safetensors (decode_safetensors; TensorFile::source names it in
/// errors) into `store` (whose parameters must match the file's by name, shape and dtype, in both directions)
/// and, if `optimizer` is non-null, restores its state, step count and learning rate (the file must hold state
/// of the same optimizer kind, for parameters of the store, with parameter shapes). Returns the metadata.
/// Throws InputError naming the file and the offending tensor or key (also for optimizer state the optimizer
/// would refuse: Optimizer::restore_problem); nothing is modified when it throws.
template <class Scalar>
CheckpointInfo load_checkpoint(const TensorFile& f, ad::ParameterStore<Scalar>& store,
                               optim::Optimizer<Scalar>* optimizer) {
  if (f.meta("format") != detail::checkpoint_format)
    detail::checkpoint_error(
        f, "__metadata__ 'format'",
        "expected '" + std::string(detail::checkpoint_format) + "', got '" + f.meta("format") + "'");
  CheckpointInfo info;
  info.config = parse_json_input(f.meta("config"), f.source, 0, "__metadata__ 'config'");
  if (f.metadata.count("trainer") != 0)
    info.trainer = parse_json_input(f.meta("trainer"), f.source, 0, "__metadata__ 'trainer'");
  info.step = detail::parse_int_meta(f, "step");
  info.epoch = detail::parse_int_meta(f, "epoch");

  auto shape_of = [](const RowMatrix<Scalar>& m) {
    return std::vector<std::int64_t>{static_cast<std::int64_t>(m.rows()), static_cast<std::int64_t>(m.cols())};
  };
  auto check_tensor = [&](const std::string& name, const Tensor& t, const RowMatrix<Scalar>& like) {
    if (t.dtype() != dtype_of<Scalar>())
      detail::checkpoint_error(f, "tensor '" + name + "'",
                               "dtype is " + std::string(dtype_name(t.dtype())) + ", the model uses " +
                                   std::string(dtype_name(dtype_of<Scalar>())));
    if (t.shape() != shape_of(like))
      detail::checkpoint_error(f, "tensor '" + name + "'",
                               "shape " + detail::shape_string(t.shape()) + " does not match the model's " +
                                   detail::shape_string(shape_of(like)));
  };
  const std::string prefix = detail::optimizer_prefix;
  for (const ad::Parameter<Scalar>& p : store) {
    const auto it = f.tensors.find(p.name);
    if (it == f.tensors.end())
      detail::checkpoint_error(f, "tensor '" + p.name + "'", "the model has this parameter, the checkpoint does not");
    check_tensor(p.name, it->second, p.value);
  }
  typename optim::Optimizer<Scalar>::State state;
  for (const auto& [name, t] : f.tensors) {
    if (name.rfind(prefix, 0) != 0) {
      if (!store.contains(name))
        detail::checkpoint_error(f, "tensor '" + name + "'", "the checkpoint has this parameter, the model does not");
      continue;
    }
    if (optimizer == nullptr) continue;
    const std::string rest = name.substr(prefix.size());
    const auto slash = rest.rfind('/');
    const std::string pname = slash == std::string::npos ? std::string() : rest.substr(0, slash);
    const std::string buf = slash == std::string::npos ? std::string() : rest.substr(slash + 1);
    const ad::Parameter<Scalar>* p = store.find(pname);
    if (p == nullptr || buf.empty())
      detail::checkpoint_error(f, "tensor '" + name + "'", "optimizer state for a parameter the model does not have");
    if (buf == "step") {
      if (t.dtype() != DType::I64 || !t.shape().empty())
        detail::checkpoint_error(f, "tensor '" + name + "'", "expected an I64 scalar step count");
      state[pname].step = t.template values<std::int64_t>()[0];
    } else {
      check_tensor(name, t, p->value);
      state[pname].buffers[buf] = t.template to_matrix<Scalar>();
    }
  }
  if (optimizer != nullptr) {
    if (f.meta("optimizer") != optimizer->kind())
      detail::checkpoint_error(f, "__metadata__ 'optimizer'",
                               "the checkpoint holds '" + f.meta("optimizer") + "' state, loading into '" +
                                   std::string(optimizer->kind()) + "'");
    const std::int64_t steps = detail::parse_int_meta(f, "optimizer.steps");
    const double lr = detail::parse_double_meta(f, "optimizer.lr");
    for (const auto& [pname, s] : state)
      if (f.tensors.count(prefix + pname + "/step") == 0)
        detail::checkpoint_error(f, "tensor '" + prefix + pname + "/step'",
                                 "missing (the parameter has optimizer buffers)");
    if (auto p = optimizer->restore_problem(state, steps, lr))
      detail::checkpoint_error(f, p->where.empty() ? "__metadata__ 'optimizer." + p->what + "'"
                                                   : "tensor '" + prefix + p->where + "/" + p->what + "'",
                               p->problem);
    optimizer->restore(std::move(state), steps, lr);
  }
  for (ad::Parameter<Scalar>& p : store) p.value = f.tensors.at(p.name).template to_matrix<Scalar>();
  return info;
}

/// Loads the checkpoint file at `path` (written by save_checkpoint): load_safetensors, then load_checkpoint
/// of the decoded file, with the same checks and guarantees.
template <class Scalar>
CheckpointInfo load_checkpoint(const std::filesystem::path& path, ad::ParameterStore<Scalar>& store,
                               optim::Optimizer<Scalar>* optimizer) {
  return load_checkpoint(load_safetensors(path), store, optimizer);
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_IO_CHECKPOINT(PREFIX, Scalar) \
  PREFIX template void save_checkpoint<Scalar>(const std::filesystem::path&, const ad::ParameterStore<Scalar>&, const optim::Optimizer<Scalar>*, const CheckpointInfo&); \
  PREFIX template CheckpointInfo load_checkpoint<Scalar>(const TensorFile&, ad::ParameterStore<Scalar>&, optim::Optimizer<Scalar>*); \
  PREFIX template CheckpointInfo load_checkpoint<Scalar>(const std::filesystem::path&, ad::ParameterStore<Scalar>&, optim::Optimizer<Scalar>*);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_IO_CHECKPOINT)

}  // namespace dyngraph::io
