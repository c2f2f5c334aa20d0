// train::fit over MPI (dyngraph::distributed), run by ctest under `mpirun --oversubscribe -np 2` (tests/train/extra.cmake).
//
//   mpi_fit same-as-threads           2 ranks x 1 thread train 12 steps; rank 0 then trains the same problem in one
//                                     process with DataParallel on 2 threads: the weights must be equal bit for bit
//   mpi_fit train RUN_DIR [KILL_CALL [STEPS]]
//                                     train (or resume) RUN_DIR to step STEPS (default 12), last.safetensors every 3
//                                     steps; with KILL_CALL > 0, rank 1 kills itself (SIGKILL) in its KILL_CALL-th
//                                     loss call (it runs 3 samples of a full batch, 2 of an epoch's last: call 21 is
//                                     in step 8)
//   mpi_fit compare DIR_A DIR_B       (no MPI) every tensor of DIR_A/last.safetensors equals DIR_B's, bit for bit
#include <algorithm>
#include <atomic>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "dyngraph/autodiff/elementwise.hpp"
#include "dyngraph/autodiff/linalg.hpp"
#include "dyngraph/autodiff/reduce.hpp"
#include "dyngraph/autodiff/unary.hpp"
#include "dyngraph/distributed.hpp"
#include "dyngraph/io/safetensors.hpp"
#include "dyngraph/train.hpp"
#include "train/tiny_model.hpp"

using namespace dyngraph;

namespace {

constexpr Index kSamples = 23;  // batches of 5: the last one of an epoch holds 3 (slices of 1 and 2)
constexpr std::int64_t kSteps = 12;

// y = a fixed map of sin-features x; the model is train/tiny_model.hpp.
struct Problem {
  std::vector<RowMatrix<float>> x, y;
  Problem() {
    for (Index i = 0; i < kSamples; ++i) {
      RowMatrix<float> xi(1, 3), yi(1, 2);
      for (Index c = 0; c < 3; ++c) xi(0, c) = std::sin(0.7f * static_cast<float>(i) + 1.3f * static_cast<float>(c));
      for (Index c = 0; c < 2; ++c) yi(0, c) = std::tanh(xi(0, c) - 0.5f * xi(0, c + 1));
      x.push_back(xi);
      y.push_back(yi);
    }
  }
};

using testing::add_tiny_model;
using testing::tiny_model_predict;

auto loss_fn(ad::ParameterStore<float>& s, const Problem& p, std::int64_t kill_call) {
  auto calls = std::make_shared<std::atomic<std::int64_t>>(0);
  return [&s, &p, kill_call, calls](ad::Tape<float>& tape, const train::Sample& sample) {
    if (kill_call > 0 && ++*calls == kill_call) std::raise(SIGKILL);
    auto diff = ad::sub(tiny_model_predict(s, tape, p.x[static_cast<std::size_t>(sample.index)]),
                        tape.constant_ref(p.y[static_cast<std::size_t>(sample.index)]));
    train::Loss<float> l;
    l.total = ad::mean(ad::square(diff));
    l.terms = {{"mse", l.total}};
    if (sample.index == 0) l.total = ad::add(l.total, ad::mean(ad::square(tape.param(s.at("rare")))));
    return l;
  };
}

// 1 thread per rank, seed 1 (the defaults).
train::TrainOptions options() {
  train::TrainOptions o;
  o.epochs = 0;
  o.max_steps = kSteps;
  o.batch_size = 5;
  o.adam.lr = 0.05;
  o.progress = train::ProgressMode::lines;  // not a bar: the kill test reads the "resuming" message
  return o;
}

// Validation: each rank sums the squared errors of its share of the samples (i % ranks == rank); the sums are
// added over ranks (train::sum_over_ranks) and divided by the sample count.
std::function<train::Metrics()> validation(ad::ParameterStore<float>& s, const Problem& p, train::Communicator* comm) {
  return [&s, &p, comm] {
    const int rank = comm != nullptr ? comm->rank() : 0, ranks = comm != nullptr ? comm->size() : 1;
    ad::Tape<float> tape;
    ad::NoGradGuard<float> no_grad(tape);
    train::Metrics sums{{"val_mse", 0.0}};
    for (Index i = rank; i < kSamples; i += ranks) {
      tape.reset();
      auto d = ad::sub(tiny_model_predict(s, tape, p.x[static_cast<std::size_t>(i)]),
                       tape.constant_ref(p.y[static_cast<std::size_t>(i)]));
      sums["val_mse"] += static_cast<double>(ad::mean(ad::square(d)).value()(0, 0));
    }
    if (comm != nullptr) sums = train::sum_over_ranks(*comm, sums);
    sums["val_mse"] /= static_cast<double>(kSamples);
    return sums;
  };
}

bool same_bits(const RowMatrix<float>& a, const RowMatrix<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(float) * static_cast<std::size_t>(a.size())) == 0;
}

int same_as_threads(const std::shared_ptr<distributed::MpiCommunicator>& comm) {
  const Problem problem;
  ad::ParameterStore<float> store;
  add_tiny_model(store);
  train::TrainOptions o = options();
  o.communicator = comm;
  const train::TrainResult r = train::fit(store, kSamples, loss_fn(store, problem, 0),
                                          validation(store, problem, comm.get()), o);
  if (comm->rank() != 0) return 0;
  ad::ParameterStore<float> alone;
  add_tiny_model(alone);
  train::TrainOptions single = options();
  single.threads = comm->size();
  const train::TrainResult q = train::fit(alone, kSamples, loss_fn(alone, problem, 0), validation(alone, problem, nullptr), single);
  int differing = 0;
  for (Index i = 0; i < store.size(); ++i)
    if (!same_bits(store[i].value, alone[i].value)) {
      std::fprintf(stderr, "parameter %s differs between %d ranks x 1 thread and 1 rank x %d threads\n",
                   store[i].name.c_str(), comm->size(), comm->size());
      ++differing;
    }
  if (r.state.step != kSteps || q.state.step != kSteps) ++differing;
  // The validation sums run in another order (per rank, then over ranks): equal to float rounding only.
  const double a = r.last_metrics.at("val_mse"), b = q.last_metrics.at("val_mse");
  if (!(std::abs(a - b) <= 1e-6 * std::abs(b))) {
    std::fprintf(stderr, "val_mse %.17g (ranks) vs %.17g (threads)\n", a, b);
    ++differing;
  }
  std::printf("%s after %lld steps: %d ranks x 1 thread vs 1 rank x %d threads\n",
              differing == 0 ? "equal weights" : "DIFFERENT weights", static_cast<long long>(kSteps), comm->size(),
              comm->size());
  return differing == 0 ? 0 : 1;
}

int train_run(const std::shared_ptr<distributed::MpiCommunicator>& comm, const std::string& run_dir,
              std::int64_t kill_call, std::int64_t steps) {
  const Problem problem;
  ad::ParameterStore<float> store;
  add_tiny_model(store);
  train::TrainOptions o = options();
  o.communicator = comm;
  o.run_dir = run_dir;
  o.resume = true;
  o.checkpoint_every = 3;
  o.max_steps = steps;
  std::filesystem::create_directories(run_dir);
  const train::TrainResult r = train::fit(store, kSamples, loss_fn(store, problem, comm->rank() == 1 ? kill_call : 0),
                                          validation(store, problem, comm.get()), o);
  if (comm->rank() == 0) std::printf("trained to step %lld\n", static_cast<long long>(r.state.step));
  return 0;
}

int compare(const std::string& a, const std::string& b) {
  const io::TensorFile fa = io::load_safetensors(train::last_checkpoint_path(a));
  const io::TensorFile fb = io::load_safetensors(train::last_checkpoint_path(b));
  int differing = fa.tensors.size() == fb.tensors.size() ? 0 : 1;
  for (const auto& [name, t] : fa.tensors) {
    const auto it = fb.tensors.find(name);
    if (it == fb.tensors.end() || it->second.shape() != t.shape() || it->second.dtype() != t.dtype() ||
        !std::ranges::equal(it->second.bytes(), t.bytes())) {
      std::fprintf(stderr, "tensor %s differs\n", name.c_str());
      ++differing;
    }
  }
  std::printf("%s: %zu tensors (parameters and optimizer state)\n", differing == 0 ? "equal" : "DIFFERENT",
              fa.tensors.size());
  return differing == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (args.size() == 3 && args[0] == "compare") {
    try {
      return compare(args[1], args[2]);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s\n", e.what());
      return 1;
    }
  }
  distributed::MpiSession session(&argc, &argv);
  try {
    auto comm = std::make_shared<distributed::MpiCommunicator>(
        MPI_COMM_WORLD, distributed::MpiOptions{.bucket_bytes = 64, .timeout_seconds = 60});  // 16 floats a bucket
    if (args.size() == 1 && args[0] == "same-as-threads") return same_as_threads(comm);
    if (args.size() >= 2 && args.size() <= 4 && args[0] == "train")
      return train_run(comm, args[1], args.size() >= 3 ? std::stoll(args[2]) : 0,
                       args.size() == 4 ? std::stoll(args[3]) : kSteps);
    std::fprintf(stderr, "usage: mpi_fit same-as-threads | train RUN_DIR [KILL_CALL [STEPS]] | compare DIR_A DIR_B\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rank %d: %s\n", session.rank(), e.what());
    session.abort(1);
  }
}
