// Decodes the future of interacting particles progressively over P snapshots with mp::run_progressive, a
// model that is not ProgD (no lanes, no modes). Ground truth: particles in a 5 m box repel each other within
// 1.2 m (acceleration 10 (1 - d / 1.2) m/s^2 along the line joining them) and bounce off the walls, dt = 0.1 s.
// From the present positions and velocities, snapshot p's particle->near->particle graph (radius 2 m) is built
// from the positions decoded so far; a HeteroConv layer + head predicts each particle's offset at the end of the
// interval (coarse); the graph is rebuilt at those positions; a second layer + head predicts the interval's tau
// positions as offsets from its start (refine). Each snapshot starts from the previous refined
// features plus the encoded present state. Trained with Adam on simulated runs; prints the validation loss
// falling and writes an SVG of one validation example's 2P snapshots.
// usage: progressive_particles [--steps N] [--svg PATH] [--check RATIO]
//   --check RATIO  exit with status 1 unless the final validation loss is below RATIO x the initial one and
//                  below constant-velocity extrapolation (which ignores the walls and the repulsion)
#include <filesystem>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include "dyngraph/dyngraph.hpp"
#include "dyngraph/forecast/plot/dynamic_graph_figure.hpp"

using namespace dyngraph;

namespace {

struct Particle { static constexpr std::string_view name = "particle"; };
struct Near { static constexpr std::string_view name = "near"; };
using ParticleNear = Relation<Particle, Near, Particle>;
using Particles = Schema<NodeTypes<Particle>, Relations<ParticleNear>>;
using Graph = HeteroGraph<Particles, float>;
using Features = mp::NodeFeatures<Particles, float>;
using Decoded = mp::ProgressiveResult<Particles, float>;

constexpr Index P = 3, tau = 4, width = 16;  // snapshots, steps per snapshot, feature width
constexpr double dt = 0.1, box = 5.0, contact = 1.2, graph_radius = 2.0;  // s, m, m, m

// One run: the present state and future[t] = the positions at step t + 1 (N x 2 metres), t < P tau.
struct Example { Coordinates position, velocity; std::vector<Coordinates> future; };

Example simulate(std::mt19937_64& rng, Index n) {
  std::uniform_real_distribution<double> where(0.0, box);
  std::normal_distribution<double> speed(0.0, 0.8);
  Example ex{Coordinates(n, 2), Coordinates(n, 2), {}};
  for (Index k = 0; k < 2 * n; ++k) ex.position.data()[k] = where(rng), ex.velocity.data()[k] = speed(rng);
  Coordinates p = ex.position, v = ex.velocity;
  for (Index t = 0; t < P * tau; ++t) {
    for (Index i = 0; i < n; ++i)
      for (Index j = 0; j < n; ++j) {
        const Eigen::RowVector2d away = p.row(i) - p.row(j);
        const double d = away.norm();
        if (j != i && d < contact && d > 1e-9) v.row(i) += dt * 10.0 * (1.0 - d / contact) * away / d;
      }
    p += dt * v;
    for (Index k = 0; k < 2 * n; ++k)  // elastic walls
      if (double& x = p.data()[k]; x < 0.0 || x > box) x = x < 0.0 ? -x : 2.0 * box - x, v.data()[k] *= -1.0;
    ex.future.push_back(p);
  }
  return ex;
}

mp::HeteroConvOptions layer() {
  mp::HeteroConvOptions o;
  o.in_dims = {width};
  o.out_dim = width;
  o.hidden = 32;
  return o;
}

struct Model {
  nn::Linear<float> encoder;                        // [position (m), velocity (m/s)] -> x_0
  mp::HeteroConv<Particles, float> coarse, refine;  // one layer per stage, shared by the snapshots
  nn::MLP<float> coarse_head, refine_head;  // -> offsets (m): the interval's last (N x 2), all tau (N x 2 tau)
  Model(ad::ParameterStore<float>& s, nn::Rng& rng)
      : encoder(s, "encoder", 4, width, rng), coarse(s, "coarse", layer(), rng), refine(s, "refine", layer(), rng),
        coarse_head(s, "coarse_head", {.in = width, .hidden = 32, .out = 2}, rng),
        refine_head(s, "refine_head", {.in = width, .hidden = 32, .out = 2 * tau}, rng) {}
};

// A step: the layer on the snapshot's graph, the head on its particles; the last offset moves the particles.
auto step(const mp::HeteroConv<Particles, float>& layer, const nn::MLP<float>& head) {
  return [&layer, &head](ad::Tape<float>& tape, Index, const Graph& g, const Features& x, const Coordinates& start) {
    const Features z = layer.forward(tape, g, x);
    const ad::Var<float> offsets = head.forward(tape, z.get<Particle>());
    return mp::StepResult<Particles, float>{z, offsets, start + offsets.value().rightCols(2).cast<double>()};
  };
}

// [stages]
mp::ProgressiveStages<Particles, Particle, float> stages_of(const Model& m, const Features& x0) {
  mp::ProgressiveStages<Particles, Particle, float> s;
  s.construct = [](Index, const Coordinates& c) {  // G_p, and G'_p too (no update given)
    Graph g;
    g.set_nodes<Particle>(NodeStore<float>::with_coordinates(c));
    const EdgeList near = radius_edges(c, {.radius = graph_radius});
    g.set_edges<ParticleNear>(to_relation_store<float>(near, DistanceAttribute::none));
    return g;
  };
  s.enter = [x0](ad::Tape<float>&, Index p, const Features& previous) {  // x_p + x_0: the present state again
    Features x = previous;
    if (p > 0) x.get<Particle>() = ad::add(previous.get<Particle>(), x0.get<Particle>());
    return x;
  };
  s.coarse = step(m.coarse, m.coarse_head);
  s.refine = step(m.refine, m.refine_head);
  return s;
}
// [stages]

// Decodes `ex` and returns the loss: the mean squared error (m^2) of the refined positions plus that of the
// coarse end positions, averaged over the snapshots. Targets are offsets from each snapshot's decoded start.
ad::Var<float> loss_of(const Model& m, const Example& ex, ad::Tape<float>& tape, Decoded* keep = nullptr) {
  const Index n = ex.position.rows();
  const RowMatrix<double> state = (RowMatrix<double>(n, 4) << ex.position, ex.velocity).finished();
  Features x0;
  x0.get<Particle>() = m.encoder.forward(tape, tape.constant(state.cast<float>()));
  Decoded r = mp::run_progressive(tape, stages_of(m, x0), P, tau, ex.position, x0, keep != nullptr);
  const auto mse = [&](ad::Var<float> out, const RowMatrix<float>& target) {
    return ad::mean(ad::square(ad::sub(out, tape.constant(target))));
  };
  ad::Var<float> total;
  for (std::size_t p = 0; p < P; ++p) {
    const Coordinates& start = p == 0 ? ex.position : r.refined[p - 1].coordinates;
    RowMatrix<float> steps(n, 2 * tau);
    for (Index k = 0; k < tau; ++k) steps.middleCols(2 * k, 2) = (ex.future[tau * p + k] - start).cast<float>();
    const ad::Var<float> term = ad::add(mse(r.refined[p].output, steps), mse(r.coarse[p].output, steps.rightCols(2)));
    total = p == 0 ? term : ad::add(total, term);
  }
  if (keep) *keep = std::move(r);
  return ad::scale(total, 1.0f / static_cast<float>(P));
}

double validation_loss(const Model& m, const std::vector<Example>& val) {
  ad::Tape<float> tape;
  ad::NoGradGuard<float> no_grad(tape);
  double sum = 0;
  for (const Example& ex : val) tape.reset(), sum += loss_of(m, ex, tape).value()(0, 0);
  return sum / static_cast<double>(val.size());
}

// The same loss for constant-velocity extrapolation (its coarse end is its refined end), for scale.
double constant_velocity_loss(const std::vector<Example>& val) {
  double sum = 0;
  for (const Example& ex : val)
    for (Index t = 0; t < P * tau; ++t) {
      const double e = (ex.position + dt * (t + 1) * ex.velocity - ex.future[t]).squaredNorm();
      sum += (e / tau + (t % tau == tau - 1 ? e : 0.0)) / static_cast<double>(2 * ex.position.rows() * P);
    }
  return sum / static_cast<double>(val.size());
}

}  // namespace

int main(int argc, char** argv) {
  int steps = 1500;
  double check_ratio = 0;
  std::filesystem::path svg = "progressive_particles.svg";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], value = argv[i + 1];
    if (a == "--steps") steps = std::stoi(value);
    else if (a == "--svg") svg = value;
    else if (a == "--check") check_ratio = std::stod(value);
    else return std::cerr << "unknown option " << a << "\n", 2;
  }
  std::mt19937_64 rng(5);
  std::vector<Example> train, val;
  for (int k = 0; k < 256; ++k) train.push_back(simulate(rng, 6 + k % 5));
  for (int k = 0; k < 32; ++k) val.push_back(simulate(rng, 8));
  ad::ParameterStore<float> store;
  nn::Rng init(3);
  const Model model(store, init);
  optim::Adam<float> adam({.lr = 3e-3});
  const double initial = validation_loss(model, val), baseline = constant_velocity_loss(val);
  std::cout << train.size() << " training runs, " << store.scalar_count() << " parameters, P = " << P
            << " snapshots of " << tau << " steps\nconstant velocity: validation loss " << baseline
            << " m^2\nstep 0: validation loss " << initial << " m^2\n";
  ad::Tape<float> tape;
  const int batch = 8;
  for (int step = 1; step <= steps; ++step) {
    store.zero_grad();
    for (int b = 0; b < batch; ++b) {
      tape.reset();
      ad::backward(ad::scale(loss_of(model, train[rng() % train.size()], tape), 1.0f / batch));
    }
    optim::clip_grad_norm(store, 1.0);
    adam.step(store);
    if (step % 100 == 0) std::cout << "step " << step << ": validation loss " << validation_loss(model, val) << "\n";
  }
  const double final_loss = validation_loss(model, val);
  std::cout << "final validation loss " << final_loss << " m^2 = " << final_loss / initial << " x initial\n";
  // [plot]
  Decoded shown;  // one validation run, recorded: G_p at the decoded positions, G'_p at the coarse ones
  loss_of(model, val.front(), tape, &shown);
  const auto views = forecast::plot::snapshot_views<ParticleNear>(
      shown.snapshots, [](const Snapshot<Particles, float>& s) { return mp::progressive_snapshot_name(s.index()); });
  forecast::plot::dynamic_graph_figure(views, nullptr, {.margin_m = 1.0}).write(svg);
  // [plot]
  std::cout << "wrote " << views.size() << " snapshots to " << svg.string() << "\n";
  if (check_ratio > 0 && !(final_loss < check_ratio * initial && final_loss < baseline)) {
    std::cerr << "the validation loss is not below " << check_ratio << " x its initial value and constant velocity\n";
    return 1;
  }
  return 0;
}
