// A scripted progressive decoder shared by the tests of this folder. Three particles and one lane node. Per
// snapshot the steps move particle 1 by -0.5 m (coarse) and -1 m (refine) along x from where the snapshot
// starts; the others stay. Particle 1 starts 4 m from particle 0 and 1 m right of the lane node's x.
//
// Graphs: particle->near->particle within 2.5 m (inclusive), lane->to->particle within L1 2 m (strict). Particle
// 1's x at G_p / G'_p for p = 0, 1, 2 is 4, 3.5, 3, 2.5, 2, 1.5, so (hand-checked):
//   near edges (0 <-> 1):   none, none, none, both, both, both      (2.5 m is on the radius: inclusive)
//   lane edge (lane -> 1):  none, yes, yes, yes, none, none         (L1 2 m at x = 4 and x = 2: strict)
// Features: enter adds 10, a step adds 1, between doubles, so x_{p+1} = 2 (x_p + 11) + 1: 0 -> 23 -> 69 -> 161.
#pragma once

#include <string>
#include <vector>

#include "dyngraph/autodiff/elementwise.hpp"
#include "dyngraph/edges.hpp"
#include "dyngraph/mp/progressive.hpp"

namespace progressive_test {

using namespace dyngraph;

struct Particle {
  static constexpr std::string_view name = "particle";
};
struct Lane {
  static constexpr std::string_view name = "lane";
};
struct Near {
  static constexpr std::string_view name = "near";
};
struct To {
  static constexpr std::string_view name = "to";
};
using ParticleNear = Relation<Particle, Near, Particle>;
using LaneToParticle = Relation<Lane, To, Particle>;
using Scene = Schema<NodeTypes<Particle, Lane>, Relations<ParticleNear, LaneToParticle>>;

template <class Scalar>
using Stages = mp::ProgressiveStages<Scene, Particle, Scalar>;
template <class Scalar>
using Features = mp::NodeFeatures<Scene, Scalar>;

inline Coordinates initial_coordinates() {
  Coordinates c(3, 2);
  c << 0, 0, 4, 0, 10, 0;
  return c;
}

inline Coordinates lane_coordinates() {
  Coordinates c(1, 2);
  c << 3, 1;
  return c;
}

/// The graph of the file comment with the particles at `particles` (features: none).
template <class Scalar>
HeteroGraph<Scene, Scalar> scene_graph(const Coordinates& particles) {
  HeteroGraph<Scene, Scalar> g;
  g.template set_nodes<Particle>(NodeStore<Scalar>::with_coordinates(particles));
  g.template set_nodes<Lane>(NodeStore<Scalar>::with_coordinates(lane_coordinates()));
  g.template set_edges<ParticleNear>(
      to_relation_store<Scalar>(radius_edges(particles, {.radius = 2.5}), DistanceAttribute::metres));
  g.template set_edges<LaneToParticle>(to_relation_store<Scalar>(radius_edges(
      lane_coordinates(), particles, {.radius = 2.0, .metric = Metric::l1, .boundary = Boundary::strict}),
      DistanceAttribute::metres));
  return g;
}

/// Particle 1's motion per snapshot when a step moves it by `fraction` of the refine step (N x 2 metres).
inline Coordinates motion(double fraction) {
  Coordinates m = Coordinates::Zero(3, 2);
  m(1, 0) = -fraction;
  return m;
}

/// Every node type's features plus `s`.
template <class Scalar>
Features<Scalar> shifted(const Features<Scalar>& x, Scalar s) {
  Features<Scalar> out;
  for (std::size_t t = 0; t < Scene::num_node_types; ++t) out.at(t) = ad::add_scalar(x.at(t), s);
  return out;
}

/// One call the loop made: which stage, for which p, and the particle coordinates it was given (construct,
/// update) or saw in its graph (steps); `start` for steps.
struct Call {
  std::string stage;
  Index p;
  Coordinates coords;
  Coordinates start;
};

/// The scripted stages of the file comment, logging every call into `log`.
inline Stages<double> scripted_stages(std::vector<Call>& log) {
  Stages<double> s;
  s.construct = [&log](Index p, const Coordinates& c) {
    log.push_back({"construct", p, c, {}});
    return scene_graph<double>(c);
  };
  s.update = [&log](Index p, const HeteroGraph<Scene, double>&, const Coordinates& c) {
    log.push_back({"update", p, c, {}});
    return scene_graph<double>(c);
  };
  const auto step = [&log](std::string name, double fraction) {
    return [&log, name, fraction](ad::Tape<double>& tape, Index p, const HeteroGraph<Scene, double>& g,
                                  const Features<double>& x, const Coordinates& start) {
      log.push_back({name, p, g.nodes<Particle>().coordinates(), start});
      const Coordinates moved = start + motion(fraction);
      return mp::StepResult<Scene, double>{shifted(x, 1.0), tape.constant(RowMatrix<double>(motion(fraction))), moved};
    };
  };
  s.coarse = step("coarse", 0.5);
  s.refine = step("refine", 1.0);
  s.enter = [&log](ad::Tape<double>&, Index p, const Features<double>& previous) {
    log.push_back({"enter", p, {}, {}});
    return shifted(previous, 10.0);
  };
  s.between = [&log](ad::Tape<double>&, Index p, const mp::StepResult<Scene, double>& coarse) {
    log.push_back({"between", p, {}, {}});
    Features<double> doubled;
    for (std::size_t t = 0; t < Scene::num_node_types; ++t) doubled.at(t) = ad::scale(coarse.features.at(t), 2.0);
    return doubled;
  };
  return s;
}

/// x_0: zero features of width 1 for every node type.
inline Features<double> zero_features(ad::Tape<double>& tape) {
  Features<double> x;
  x.get<Particle>() = tape.constant(RowMatrix<double>::Zero(3, 1));
  x.get<Lane>() = tape.constant(RowMatrix<double>::Zero(1, 1));
  return x;
}

}  // namespace progressive_test
