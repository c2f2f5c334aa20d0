#include <doctest/doctest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "dyngraph/autodiff/elementwise.hpp"
#include "dyngraph/autodiff/linalg.hpp"
#include "dyngraph/autodiff/reduce.hpp"
#include "dyngraph/autodiff/unary.hpp"
#include "dyngraph/io/checkpoint.hpp"
#include "dyngraph/util/atomic_file.hpp"
#include "dyngraph/train.hpp"
#include "test_support.hpp"
#include "train/tiny_model.hpp"

using namespace dyngraph;

namespace {

// A tiny regression problem: y = tanh(x A^T) B^T with fixed A (3 -> 4) and B (4 -> 2); the model is the same
// shape with its own initial weights, so a few hundred steps must lower the validation loss.
struct Problem {
  std::vector<RowMatrix<float>> x, y;
  explicit Problem(int n, int offset) {
    for (int i = 0; i < n; ++i) {
      RowMatrix<float> xi(1, 3), yi(1, 2);
      for (Index c = 0; c < 3; ++c) xi(0, c) = std::sin(0.7f * static_cast<float>(i + offset) + 1.3f * static_cast<float>(c));
      for (Index c = 0; c < 2; ++c) {
        float h = 0;
        for (Index k = 0; k < 3; ++k) h += std::tanh(xi(0, k) * static_cast<float>(c + k + 1) * 0.5f);
        yi(0, c) = h;
      }
      x.push_back(xi);
      y.push_back(yi);
    }
  }
};

using testing::add_tiny_model;
using testing::tiny_model_predict;

// The loss callback: total = squared error, one extra named term (its root) for the log.
auto loss_fn(ad::ParameterStore<float>& s, const Problem& p) {
  return [&s, &p](ad::Tape<float>& tape, const train::Sample& sample) {
    auto diff = ad::sub(tiny_model_predict(s, tape, p.x[static_cast<std::size_t>(sample.index)]),
                        tape.constant_ref(p.y[static_cast<std::size_t>(sample.index)]));
    train::Loss<float> l;
    l.total = ad::mean(ad::square(diff));
    l.terms = {{"mse", l.total}, {"rms", ad::sqrt(l.total)}};
    if (sample.index == 0) l.total = ad::add(l.total, ad::mean(ad::square(tape.param(s.at("rare")))));
    return l;
  };
}

double validation_loss(ad::ParameterStore<float>& s, const Problem& p) {
  ad::Tape<float> tape;
  ad::NoGradGuard<float> no_grad(tape);
  double total = 0;
  for (std::size_t i = 0; i < p.x.size(); ++i) {
    tape.reset();
    const auto d = ad::sub(tiny_model_predict(s, tape, p.x[i]), tape.constant_ref(p.y[i]));
    total += ad::mean(ad::square(d)).value()(0, 0);
  }
  return total / static_cast<double>(p.x.size());
}

train::TrainOptions quiet_options(const std::filesystem::path& dir) {
  train::TrainOptions o;
  o.run_dir = dir;
  o.batch_size = 5;
  o.threads = 2;
  o.epochs = 4;
  o.adam.lr = 0.02;
  o.progress = train::ProgressMode::off;
  o.best_metric = "val_loss";
  return o;
}

bool bit_identical(const ad::ParameterStore<float>& a, const ad::ParameterStore<float>& b) {
  for (const auto& p : a) {
    const auto& q = b.at(p.name).value;
    if (q.rows() != p.value.rows() || q.cols() != p.value.cols()) return false;
    if (std::memcmp(q.data(), p.value.data(), sizeof(float) * static_cast<std::size_t>(q.size())) != 0) return false;
  }
  return true;
}

std::vector<nlohmann::json> read_log(const std::filesystem::path& file) {
  std::vector<nlohmann::json> out;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) out.push_back(nlohmann::json::parse(line));
  return out;
}

struct Interrupted {};

}  // namespace

TEST_CASE("train::fit: a short run lowers the validation loss and writes last, best and the log") {
  testing::ScratchDir dir("fit");
  const Problem train_set(40, 0), val_set(10, 100);
  ad::ParameterStore<float> store;
  add_tiny_model(store);
  const double before = validation_loss(store, val_set);
  auto o = quiet_options(dir.path());
  o.epochs = 30;
  const auto r = train::fit(store, 40, loss_fn(store, train_set),
                            [&] { return train::Metrics{{"val_loss", validation_loss(store, val_set)}}; }, o);
  const double after = validation_loss(store, val_set);
  CHECK(after < 0.2 * before);
  CHECK(r.state.step == 30 * 8);  // 40 samples / 5 per batch = 8 steps per epoch
  CHECK(r.stop_reason == "epochs");
  CHECK(r.last_metrics.at("val_loss") == doctest::Approx(after));
  CHECK(std::filesystem::is_regular_file(dir.path() / "last.safetensors"));
  CHECK(std::filesystem::is_regular_file(dir.path() / "best.safetensors"));
  const auto log = read_log(dir.path() / "log.jsonl");
  int steps = 0, epochs = 0;
  for (const auto& j : log) {
    if (j["type"] == "step") {
      ++steps;
      CHECK(j["terms"].contains("rms"));
      CHECK(j["lr"].get<double>() > 0);
    }
    if (j["type"] == "epoch") ++epochs;
  }
  CHECK(steps == 240);
  CHECK(epochs == 30);
  // best.safetensors holds the weights of the best validation, with the trainer state.
  ad::ParameterStore<float> best;
  add_tiny_model(best);
  const io::CheckpointInfo info = io::load_checkpoint<float>(dir.path() / "best.safetensors", best, nullptr);
  const auto state = train::TrainerState::from_json(info.trainer, "best");
  REQUIRE(state.best_value);
  CHECK(validation_loss(best, val_set) == doctest::Approx(*state.best_value));
  CHECK(*state.best_value <= after + 1e-12);
}

TEST_CASE("train::fit: resuming after a crash ends bit-identical to an uninterrupted run (same threads)") {
  const Problem train_set(23, 0), val_set(6, 50);  // 23 samples, batches of 5: the last batch of an epoch has 3
  auto validate_with = [&](ad::ParameterStore<float>& s) {
    return [&s, &val_set] { return train::Metrics{{"val_loss", validation_loss(s, val_set)}}; };
  };
  testing::ScratchDir straight_dir("fit-straight"), resumed_dir("fit-resumed");
  ad::ParameterStore<float> straight;
  add_tiny_model(straight);
  auto o = quiet_options(straight_dir.path());
  o.checkpoint_every = 3;
  train::fit(straight, 23, loss_fn(straight, train_set), validate_with(straight), o);

  // Three processes: the first dies inside a step (after 37 loss calls), the second inside its second
  // validation (between a step and the saves after it), the third runs to the end.
  for (int segment = 0; segment < 3; ++segment) {
    CAPTURE(segment);
    ad::ParameterStore<float> s;
    add_tiny_model(s);  // a fresh process: initial weights, replaced by the checkpoint's
    auto o2 = quiet_options(resumed_dir.path());
    o2.checkpoint_every = 3;
    o2.resume = true;
    auto inner = loss_fn(s, train_set);
    std::atomic<int> loss_calls{0};
    int validations = 0;
    auto loss = [&](ad::Tape<float>& tape, const train::Sample& sample) {
      if (segment == 0 && loss_calls.fetch_add(1) >= 37) throw Interrupted{};
      return inner(tape, sample);
    };
    auto validate = [&] {
      if (segment == 1 && ++validations == 2) throw Interrupted{};
      return train::Metrics{{"val_loss", validation_loss(s, val_set)}};
    };
    if (segment < 2) {
      CHECK_THROWS_AS(train::fit(s, 23, loss, validate, o2), Interrupted);
      continue;
    }
    const auto r = train::fit(s, 23, loss, validate, o2);
    CHECK(r.resumed);
    CHECK(bit_identical(s, straight));
    // The log reads like the uninterrupted one (same entries, same losses).
    const auto a = read_log(straight_dir.path() / "log.jsonl"), b = read_log(resumed_dir.path() / "log.jsonl");
    REQUIRE(a.size() == b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      CHECK(a[i]["step"] == b[i]["step"]);
      CHECK(a[i]["type"] == b[i]["type"]);
      if (a[i]["type"] == "step") CHECK(a[i]["loss"] == b[i]["loss"]);
    }
  }
}

TEST_CASE("train::fit: a NaN stops the run naming the step and the term; the last checkpoint stays loadable") {
  testing::ScratchDir dir("fit-nan");
  Problem data(20, 0);
  data.x[13](0, 1) = std::numeric_limits<float>::quiet_NaN();  // one bad input sample
  ad::ParameterStore<float> store;
  add_tiny_model(store);
  auto o = quiet_options(dir.path());
  o.checkpoint_every = 2;
  o.epochs = 3;
  std::int64_t failed_step = 0;
  std::string term;
  try {
    train::fit(store, 20, loss_fn(store, data), {}, o);
  } catch (const train::NonFiniteLossError& e) {
    failed_step = e.step();
    term = e.term();
    CHECK(std::string(e.what()).find("loss term 'total'") != std::string::npos);
    CHECK(std::string(e.what()).find("sample 13") != std::string::npos);
  }
  // Sample 13 is in the first batch of epoch 1 that contains it: find that step from the epoch order.
  const auto order = train::epoch_order(o.seed, 0, 20);
  const auto at = std::find(order.begin(), order.end(), Index{13}) - order.begin();
  CHECK(failed_step == at / 5 + 1);
  CHECK(term == "total");
  ad::ParameterStore<float> reloaded;
  add_tiny_model(reloaded);
  if (failed_step > 2) {
    const auto info = io::load_checkpoint<float>(dir.path() / "last.safetensors", reloaded, nullptr);
    CHECK(info.step == (failed_step - 1) / 2 * 2);
    for (const auto& p : reloaded) CHECK(p.value.allFinite());
  } else {
    CHECK_FALSE(std::filesystem::exists(dir.path() / "last.safetensors"));
  }
}

TEST_CASE("train::fit: a corrupt checkpoint is refused naming the file; another setup's checkpoint too") {
  testing::ScratchDir dir("fit-corrupt");
  const Problem data(10, 0);
  ad::ParameterStore<float> store;
  add_tiny_model(store);
  auto o = quiet_options(dir.path());
  o.epochs = 1;
  train::fit(store, 10, loss_fn(store, data), {}, o);
  o.resume = true;
  o.batch_size = 4;
  try {
    train::fit(store, 10, loss_fn(store, data), {}, o);
    FAIL("a different batch size was accepted");
  } catch (const InputError& e) {
    CHECK(e.file() == (dir.path() / "last.safetensors").string());
    CHECK(e.field() == "trainer.batch_size");
  }
  o.batch_size = 5;
  const auto last = dir.path() / "last.safetensors";
  std::string bytes;
  {
    std::ifstream in(last, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  bytes.resize(bytes.size() - 7);  // truncated
  write_file_atomically(last, bytes);
  try {
    train::fit(store, 10, loss_fn(store, data), {}, o);
    FAIL("a truncated checkpoint was accepted");
  } catch (const InputError& e) {
    CHECK(e.file() == last.string());
  }
}

TEST_CASE("train::LearningRatePlan: warm-up, cosine to the minimum, and the time bound") {
  const auto p = train::LearningRatePlan::for_bounds(100, 0, 0.05, 100, 0.1);
  CHECK(p.warmup_steps == 5);
  CHECK(p.factor(0, 0) == doctest::Approx(0.2));
  CHECK(p.factor(4, 0) == doctest::Approx(1.0));
  CHECK(p.factor(5, 0) == doctest::Approx(1.0));
  CHECK(p.factor(5 + 95 / 2, 0) == doctest::Approx(0.1 + 0.9 * 0.5 * (1 + std::cos(M_PI * 47.0 / 95.0))));
  CHECK(p.factor(100, 0) == doctest::Approx(0.1));
  CHECK(p.factor(1000, 0) == doctest::Approx(0.1));
  CHECK(train::LearningRatePlan::for_bounds(10000, 0, 0.05, 100, 0.1).warmup_steps == 100);
  const auto timed = train::LearningRatePlan::for_bounds(0, 60, 0.05, 10, 0.0);
  CHECK(timed.warmup_steps == 10);
  CHECK(timed.factor(50, 30) == doctest::Approx(0.5));  // half the time: cos(pi / 2)
  CHECK(timed.factor(50, 90) == doctest::Approx(0.0));
}

TEST_CASE("train::epoch_order: a permutation fixed by (seed, epoch)") {
  const auto a = train::epoch_order(7, 0, 50), b = train::epoch_order(7, 0, 50), c = train::epoch_order(7, 1, 50);
  CHECK(a == b);
  CHECK(a != c);
  auto sorted = a;
  std::sort(sorted.begin(), sorted.end());
  for (Index i = 0; i < 50; ++i) CHECK(sorted[static_cast<std::size_t>(i)] == i);
}

TEST_CASE("train::ProgressBar: plain lines off a terminal, redraws with \\r on one") {
  std::ostringstream lines, bar;
  {
    train::ProgressBar p(lines, train::ProgressMode::lines, 3600);
    p.update({1, 2, 3, 10, 0.5, 1e-3, 12.25, 75});
    p.update({1, 2, 4, 10, 0.4, 1e-3, 12.25, 70});  // within the interval: not printed
    p.update({2, 2, 10, 10, 0.3, 1e-3, 12.25, 0}, true);
  }
  CHECK(lines.str() ==
        "epoch 1/2  step 3/10  loss 0.5  lr 0.001  12.2 samples/s  ETA 1m15s\n"
        "epoch 2/2  step 10/10  loss 0.3  lr 0.001  12.2 samples/s  ETA 0s\n");
  {
    train::ProgressBar p(bar, train::ProgressMode::bar);
    p.update({1, 0, 1, 0, 2, 1e-3, 1, -1});
    p.message("validation");
  }
  CHECK(bar.str() == "\repoch 1  step 1  loss 2  lr 0.001  1.0 samples/s  ETA ?\nvalidation\n");
}
