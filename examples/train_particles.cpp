// Trains a small dynamic-graph model end to end on interacting particles.
//
// Ground truth: particles in a 6 m x 6 m box repel each other within 1.5 m (force k (1 - d / r) along the
// line joining them) and move with v' = v + a dt, p' = p + v' dt (dt = 0.1 s). Every time step is one
// snapshot; its particle->near->particle graph is rebuilt from the positions with the radius builder. The
// model is one HeteroConv layer (sum of MLP messages on [x_i, x_j, c_j - c_i, |c_j - c_i|]) that reads the
// velocity of each particle and predicts its next velocity v' (m/s), so it has to learn the repulsion from
// the relative positions. Training is dyngraph::train::fit: shuffled epochs, AdamW with warm-up + cosine
// schedule, global-norm clipping, data-parallel batches, validation after every epoch, a progress bar, and a run
// folder with last/best checkpoints and a JSON-lines log; the best checkpoint is reloaded to check it.
//
// usage: train_particles [--steps N] [--threads T] [--run-dir DIR] [--check RATIO]
//   --check RATIO  exit with status 1 unless the final validation loss is below RATIO x the initial one and
//                  below the constant-velocity baseline (which only a model of the interaction can beat)
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include "dyngraph/dyngraph.hpp"

using namespace dyngraph;

namespace {

struct Particle {
  static constexpr std::string_view name = "particle";
};
struct Near {
  static constexpr std::string_view name = "near";
};
using ParticleNear = Relation<Particle, Near, Particle>;
using Particles = Schema<NodeTypes<Particle>, Relations<ParticleNear>>;

constexpr double radius = 1.5;     // metres
constexpr double stiffness = 8.0;  // m/s^2 at contact
constexpr double dt = 0.1;         // seconds

// One training example: the snapshot graph (features = velocity, m/s) and the next velocity of every particle.
struct Example {
  HeteroGraph<Particles, float> graph;
  RowMatrix<float> next_velocity;
};

HeteroGraph<Particles, float> snapshot(const Coordinates& p, const Coordinates& v) {
  HeteroGraph<Particles, float> g;
  g.set_nodes<Particle>(NodeStore<float>::with_coordinates(p, v.cast<float>()));
  g.set_edges<ParticleNear>(
      to_relation_store<float>(radius_edges(p, RadiusOptions{.radius = radius}), DistanceAttribute::none));
  return g;
}

// Simulates `runs` independent boxes for `steps` steps each; every step is one example.
std::vector<Example> simulate(int runs, int steps, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> pos(0.0, 6.0);
  std::normal_distribution<double> vel(0.0, 0.7);
  std::vector<Example> out;
  for (int r = 0; r < runs; ++r) {
    const Index n = 10 + r % 7;
    Coordinates p(n, 2), v(n, 2);
    for (Index i = 0; i < p.size(); ++i) p.data()[i] = pos(rng);
    for (Index i = 0; i < v.size(); ++i) v.data()[i] = vel(rng);
    for (int s = 0; s < steps; ++s) {
      Coordinates a = Coordinates::Zero(n, 2);
      for (Index i = 0; i < n; ++i)
        for (Index j = 0; j < n; ++j) {
          const Eigen::RowVector2d d = p.row(i) - p.row(j);
          const double dist = d.norm();
          if (i != j && dist < radius && dist > 1e-9) a.row(i) += stiffness * (1.0 - dist / radius) * d / dist;
        }
      const Coordinates v_next = v + a * dt;
      out.push_back({snapshot(p, v), v_next.cast<float>()});
      p += v_next * dt;
      v = v_next;
      for (Index i = 0; i < n; ++i)  // reflect at the walls
        for (int c = 0; c < 2; ++c)
          if (p(i, c) < 0.0 || p(i, c) > 6.0) {
            p(i, c) = std::clamp(p(i, c), 0.0, 6.0);
            v(i, c) = -v(i, c);
          }
    }
  }
  return out;
}

mp::HeteroConvOptions model_options() {
  mp::HeteroConvOptions o;
  o.in_dims = {2};
  o.out_dim = 2;
  o.message_dim = 32;
  o.hidden = 32;
  o.relation.aggregation = mp::Aggregation::Sum;
  return o;
}

// Mean squared error of the predicted next velocity, (m/s)^2.
ad::Var<float> loss_of(const mp::HeteroConv<Particles, float>& model, const Example& ex, ad::Tape<float>& tape) {
  const auto z = model.forward(tape, ex.graph, mp::input_features(tape, ex.graph)).get<Particle>();
  return ad::mean(ad::square(ad::sub(z, tape.constant_ref(ex.next_velocity))));
}

double validation_loss(const mp::HeteroConv<Particles, float>& model, const std::vector<Example>& val) {
  ad::Tape<float> tape;
  ad::NoGradGuard<float> no_grad(tape);
  double total = 0;
  for (const Example& ex : val) {
    tape.reset();
    total += loss_of(model, ex, tape).value()(0, 0);
  }
  return total / static_cast<double>(val.size());
}

}  // namespace

int main(int argc, char** argv) {
  parallel::keep_freed_memory_in_process();  // training re-allocates the same temporaries every step
  int steps = 1500, threads = parallel::hardware_threads();
  double check_ratio = 0;
  std::filesystem::path run_dir;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--steps")
      steps = std::atoi(argv[i + 1]);
    else if (a == "--threads")
      threads = std::atoi(argv[i + 1]);
    else if (a == "--run-dir")
      run_dir = argv[i + 1];
    else if (a == "--check")
      check_ratio = std::atof(argv[i + 1]);
    else {
      std::cerr << "unknown option " << a << "\n";
      return 2;
    }
  }
  const std::vector<Example> train_set = simulate(12, 30, 1);
  const std::vector<Example> val = simulate(4, 10, 2);
  double baseline = 0;  // constant velocity: predict v' = v
  for (const Example& ex : val)
    baseline += (ex.graph.nodes<Particle>().features() - ex.next_velocity).squaredNorm() /
                static_cast<double>(ex.next_velocity.size());
  baseline /= static_cast<double>(val.size());

  ad::ParameterStore<float> store;
  nn::Rng rng(7);
  const mp::HeteroConv<Particles, float> model(store, "model", model_options(), rng);
  const double initial = validation_loss(model, val);
  std::cout << train_set.size() << " training snapshots, " << store.scalar_count() << " parameters, " << threads
            << " threads\n";
  std::cout << "constant-velocity baseline: validation loss " << baseline << " (m/s)^2\n";
  std::cout << "step 0: validation loss " << initial << "\n";

  // [loop]
  train::TrainOptions o;
  o.run_dir = run_dir;  // last.safetensors, best.safetensors, log.jsonl (empty: no files)
  o.max_steps = steps;
  o.epochs = 0;         // bounded by steps only: warm-up 5%, then cosine to 0.05 x lr at the last step
  o.batch_size = 16;
  o.threads = threads;
  o.adam = {.lr = 3e-3, .weight_decay = 1e-4};
  o.clip_grad_norm = 1.0;
  o.best_metric = "val_loss";
  o.config = {{"model", "particles"}, {"hidden", 32}};
  const auto loss = [&](ad::Tape<float>& tape, const train::Sample& s) {
    return train::Loss<float>{loss_of(model, train_set[static_cast<std::size_t>(s.index)], tape), {}};
  };
  const auto validate = [&] { return train::Metrics{{"val_loss", validation_loss(model, val)}}; };
  const train::TrainResult r = train::fit(store, static_cast<Index>(train_set.size()), loss, validate, o);
  // [loop]
  const double final_loss = validation_loss(model, val);

  if (!run_dir.empty()) {
    ad::ParameterStore<float> reloaded;
    nn::Rng other(99);
    const mp::HeteroConv<Particles, float> copy(reloaded, "model", model_options(), other);
    io::load_checkpoint<float>(train::best_checkpoint_path(run_dir), reloaded, nullptr);
    std::cout << "best checkpoint (step " << r.state.best_step << "): reloaded model validation loss "
              << validation_loss(copy, val) << "\n";
  }
  std::cout << "final validation loss " << final_loss << " = " << final_loss / initial << " x initial after "
            << r.state.step << " steps\n";
  if (check_ratio > 0 && !(final_loss < check_ratio * initial && final_loss < baseline)) {
    std::cerr << "loss did not fall below " << check_ratio << " x initial and below the baseline\n";
    return 1;
  }
  return 0;
}
