#include <doctest/doctest.h>

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "dyngraph/autodiff/elementwise.hpp"
#include "dyngraph/autodiff/linalg.hpp"
#include "dyngraph/autodiff/reduce.hpp"
#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/autodiff/unary.hpp"
#include "dyngraph/io.hpp"
#include "dyngraph/optim.hpp"
#include "test_support.hpp"

using namespace dyngraph;
using ad::ParameterStore;

namespace {

// A two-layer regression model y = tanh(x W1^T + b1) W2^T + b2 with deterministic initial values `seed`.
void add_model(ParameterStore<float>& s, float seed) {
  auto fill = [seed](Index r, Index c, float k) {
    RowMatrix<float> m(r, c);
    for (Index i = 0; i < m.size(); ++i) m.data()[i] = std::sin(seed + k * static_cast<float>(i + 1));
    return m;
  };
  s.add("hidden.weight", fill(4, 3, 0.7f));
  s.add("hidden.bias", fill(1, 4, 1.3f));
  s.add("out.weight", fill(2, 4, 2.1f));
  s.add("out.bias", fill(1, 2, 0.3f));
}

// One training step on batch `step` (deterministic data): forward, backward, clip, schedule, Adam step.
void train_step(ParameterStore<float>& s, optim::Optimizer<float>& opt, const optim::Schedule& schedule) {
  const std::int64_t step = opt.steps();
  RowMatrix<float> x(5, 3), y(5, 2);
  for (Index i = 0; i < x.size(); ++i) x.data()[i] = std::cos(0.37f * static_cast<float>(i + 11 * step));
  for (Index i = 0; i < y.size(); ++i) y.data()[i] = std::sin(0.91f * static_cast<float>(i + 7 * step));
  ad::Tape<float> tape;
  auto h = ad::tanh(ad::linear(tape.constant(x), tape.param(s.at("hidden.weight")), tape.param(s.at("hidden.bias"))));
  auto out = ad::linear(h, tape.param(s.at("out.weight")), tape.param(s.at("out.bias")));
  auto loss = ad::mean(ad::square(ad::sub(out, tape.constant(y))));
  s.zero_grad();
  tape.backward(loss);
  optim::clip_grad_norm(s, 0.5);
  opt.set_learning_rate(0.05 * schedule(step));
  opt.step(s);
}

/// Saves the model (seed 1) after `steps` steps of `adam` as a checkpoint with the optimizer's state.
void save_trained_checkpoint(const std::filesystem::path& path, optim::Adam<float>& adam, int steps) {
  ParameterStore<float> saved;
  add_model(saved, 1.0f);
  for (int i = 0; i < steps; ++i) train_step(saved, adam, optim::Schedule());
  io::save_checkpoint(path, saved, &adam, {});
}

bool bit_identical(const ParameterStore<float>& a, const ParameterStore<float>& b) {
  for (const auto& p : a) {
    const auto& q = b.at(p.name).value;
    if (q.rows() != p.value.rows() || q.cols() != p.value.cols()) return false;
    if (std::memcmp(q.data(), p.value.data(), sizeof(float) * static_cast<std::size_t>(q.size())) != 0) return false;
  }
  return true;
}

}  // namespace

TEST_CASE("checkpoint: save -> load -> continue is bit-identical to uninterrupted training") {
  testing::ScratchDir dir("checkpoint");
  const auto schedule = optim::linear_warmup(3).then(3, optim::cosine_decay(10, 0.1));
  for (int kind = 0; kind < 2; ++kind) {
    CAPTURE(kind);
    auto make = [kind]() -> std::unique_ptr<optim::Optimizer<float>> {
      if (kind == 0) return std::make_unique<optim::AdamW<float>>();
      return std::make_unique<optim::SGD<float>>(optim::SGDOptions{.lr = 0.05, .momentum = 0.9, .nesterov = true});
    };
    ParameterStore<float> straight;
    add_model(straight, 0.5f);
    auto opt_straight = make();
    for (int i = 0; i < 12; ++i) train_step(straight, *opt_straight, schedule);

    ParameterStore<float> first;
    add_model(first, 0.5f);
    auto opt_first = make();
    for (int i = 0; i < 5; ++i) train_step(first, *opt_first, schedule);
    const auto path = dir.path() / "ckpt.safetensors";
    io::save_checkpoint(path, first, opt_first.get(), {{{"hidden", 4}}, 5, 2});

    ParameterStore<float> resumed;
    add_model(resumed, -3.0f);  // different values: all of them must come from the file
    auto opt_resumed = make();
    const io::CheckpointInfo info = io::load_checkpoint(path, resumed, opt_resumed.get());
    CHECK(info.step == 5);
    CHECK(info.epoch == 2);
    CHECK(info.config.at("hidden") == 4);
    CHECK(opt_resumed->steps() == 5);
    CHECK(opt_resumed->learning_rate() == opt_first->learning_rate());
    CHECK(bit_identical(first, resumed));
    for (int i = 5; i < 12; ++i) train_step(resumed, *opt_resumed, schedule);
    CHECK(bit_identical(straight, resumed));
    // A resumed run without the optimizer state diverges, so the test above does depend on that state.
    ParameterStore<float> cold;
    add_model(cold, 0.0f);
    auto opt_cold = make();
    io::load_checkpoint(path, cold, static_cast<optim::Optimizer<float>*>(nullptr));
    for (int i = 0; i < 7; ++i) train_step(cold, *opt_cold, schedule);
    CHECK_FALSE(bit_identical(straight, cold));
  }
  // Only the checkpoint is left behind: the atomic writer cleaned up its temporary files.
  int entries = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path())) ++entries;
  CHECK(entries == 1);
}

TEST_CASE("checkpoint: the file is a plain safetensors state dict with documented names") {
  testing::ScratchDir dir("checkpoint-layout");
  ParameterStore<float> s;
  add_model(s, 1.0f);
  optim::Adam<float> adam;
  optim::Schedule constant;
  train_step(s, adam, constant);
  io::save_checkpoint(dir.path() / "c.safetensors", s, &adam, {});
  const io::TensorFile f = io::load_safetensors(dir.path() / "c.safetensors");
  CHECK(f.meta("format") == "dyngraph-checkpoint-1");
  CHECK(f.meta("optimizer") == "adam");
  CHECK(f.meta("optimizer.steps") == "1");
  CHECK(f.matrix<float>("out.bias") == s.at("out.bias").value);
  CHECK(f.matrix<float>("optimizer/out.bias/exp_avg") == adam.state().at("out.bias").buffers.at("exp_avg"));
  CHECK(f.at("optimizer/hidden.weight/step").values<std::int64_t>() == std::vector<std::int64_t>{1});
  CHECK(f.tensors.size() == 4 + 4 * 3);
}

TEST_CASE("checkpoint: mismatches are reported by name and leave the model untouched") {
  testing::ScratchDir dir("checkpoint-bad");
  const auto path = dir.path() / "m.safetensors";
  optim::Adam<float> adam;
  save_trained_checkpoint(path, adam, 1);

  auto expect_error = [&](ParameterStore<float>& target, optim::Optimizer<float>* opt, const std::string& text) {
    const RowMatrix<float> before = target.at("hidden.bias").value;
    try {
      io::load_checkpoint(path, target, opt);
      FAIL("load_checkpoint accepted a mismatching model");
    } catch (const InputError& e) {
      CHECK_MESSAGE(std::string(e.what()).find(text) != std::string::npos, e.what());
      CHECK_MESSAGE(std::string(e.what()).find(path.string()) == 0, e.what());
    }
    CHECK(target.at("hidden.bias").value == before);
  };
  {
    ParameterStore<float> m;
    add_model(m, 2.0f);
    m.add("extra.weight", 2, 2);
    expect_error(m, nullptr, "tensor 'extra.weight': the model has this parameter, the checkpoint does not");
  }
  {
    ParameterStore<float> m;
    m.add("hidden.weight", 4, 3);
    m.add("hidden.bias", 1, 4);
    m.add("out.weight", 2, 4);
    expect_error(m, nullptr, "tensor 'out.bias': the checkpoint has this parameter, the model does not");
  }
  {
    ParameterStore<float> m;
    m.add("hidden.weight", 4, 3);
    m.add("hidden.bias", 1, 4);
    m.add("out.weight", 3, 4);
    m.add("out.bias", 1, 2);
    expect_error(m, nullptr, "tensor 'out.weight': shape [2, 4] does not match the model's [3, 4]");
  }
  {
    ParameterStore<float> m;
    add_model(m, 2.0f);
    optim::SGD<float> sgd;
    expect_error(m, &sgd, "__metadata__ 'optimizer': the checkpoint holds 'adam' state, loading into 'sgd'");
    CHECK(sgd.steps() == 0);
  }
  {
    ParameterStore<double> d;
    d.add("hidden.weight", 4, 3);
    CHECK_THROWS_WITH_AS(io::load_checkpoint(path, d, static_cast<optim::Optimizer<double>*>(nullptr)),
                         doctest::Contains("dtype is F32, the model uses F64"), InputError);
  }
  {
    // A plain safetensors file that is not a checkpoint.
    io::TensorFile other;
    other.metadata["format"] = "pt";
    io::save_safetensors(dir.path() / "other.safetensors", other);
    ParameterStore<float> m;
    CHECK_THROWS_WITH_AS(io::load_checkpoint(dir.path() / "other.safetensors", m, &adam),
                         doctest::Contains("__metadata__ 'format': expected 'dyngraph-checkpoint-1', got 'pt'"),
                         InputError);
  }
}

TEST_CASE("checkpoint: optimizer state the optimizer itself would refuse is an error, not NaN weights later") {
  testing::ScratchDir dir("checkpoint-state");
  const auto path = dir.path() / "m.safetensors";
  optim::Adam<float> adam;
  save_trained_checkpoint(path, adam, 2);
  const io::TensorFile good = io::load_safetensors(path);

  // Rewrites the checkpoint with one change, loads it into a fresh Adam and returns the error text.
  auto error_after = [&](auto&& change) {
    io::TensorFile f = good;
    change(f);
    io::save_safetensors(path, f);
    ParameterStore<float> m;
    add_model(m, 2.0f);
    optim::Adam<float> fresh;
    try {
      io::load_checkpoint(path, m, &fresh);
    } catch (const InputError& e) {
      CHECK(fresh.steps() == 0);  // nothing restored
      CHECK(std::string(e.what()).rfind(path.string(), 0) == 0);
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  auto set_meta = [](const std::string& key, const std::string& value) {
    return [=](io::TensorFile& f) { f.metadata[key] = value; };
  };
  CHECK(error_after([](io::TensorFile&) {}) == "accepted");
  for (const char* lr : {"nan", "inf", "-0.5"})
    CHECK_MESSAGE(error_after(set_meta("optimizer.lr", lr)).find("__metadata__ 'optimizer.lr': learning rate") !=
                      std::string::npos,
                  lr);
  CHECK(error_after(set_meta("optimizer.steps", "9223372036854775807")).find("__metadata__ 'optimizer.steps': 9223372036854775807 is outside 0..") !=
        std::string::npos);
  CHECK(error_after(set_meta("optimizer.steps", "-1")).find("__metadata__ 'optimizer.steps': -1 is outside") != std::string::npos);
  auto set_step = [](std::int64_t v) {
    return [=](io::TensorFile& f) {
      f.tensors["optimizer/out.bias/step"] = io::Tensor::from_values<std::int64_t>({}, std::vector<std::int64_t>{v});
    };
  };
  CHECK(error_after(set_step(-1)).find("tensor 'optimizer/out.bias/step': -1 is outside 0..2") != std::string::npos);
  CHECK(error_after(set_step(3)).find("tensor 'optimizer/out.bias/step': 3 is outside 0..2") != std::string::npos);
  CHECK(error_after([](io::TensorFile& f) {
          RowMatrix<float> v = f.matrix<float>("optimizer/out.bias/exp_avg_sq");
          v(0, 1) = -1e-3f;
          f.tensors["optimizer/out.bias/exp_avg_sq"] = io::Tensor::from_matrix(v);
        }).find("tensor 'optimizer/out.bias/exp_avg_sq': element 1: -0.001") != std::string::npos);
  CHECK(error_after([](io::TensorFile& f) {
          RowMatrix<float> v = f.matrix<float>("optimizer/out.bias/exp_avg");
          v(0, 0) = std::numeric_limits<float>::quiet_NaN();
          f.tensors["optimizer/out.bias/exp_avg"] = io::Tensor::from_matrix(v);
        }).find("tensor 'optimizer/out.bias/exp_avg': element 0 is not finite") != std::string::npos);
  CHECK(error_after([](io::TensorFile& f) {
          f.tensors["optimizer/out.bias/momentum_buffer"] = f.tensors.at("optimizer/out.bias/exp_avg");
        }).find("tensor 'optimizer/out.bias/momentum_buffer': 'adam' keeps no buffer of this name") != std::string::npos);
}
