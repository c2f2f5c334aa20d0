#include <doctest/doctest.h>

#include <cmath>

#include "dyngraph/autodiff.hpp"
#include "dyngraph/mp.hpp"
#include "mp_fixtures.hpp"

using namespace dyngraph;
using namespace mp_test;
using mp::Aggregation;
using Vec = Eigen::VectorXd;

namespace {

// ---- brute-force oracles: per node, per edge, straight from the parameter store (plain Eigen, double)

Vec linear(const ad::ParameterStore<double>& s, const std::string& p, const Vec& x, bool bias = true) {
  Vec y = s.at(p + ".weight").value * x;
  if (bias) y += s.at(p + ".bias").value.row(0).transpose();
  return y;
}

Vec mlp(const ad::ParameterStore<double>& s, const std::string& p, const Vec& x) {
  return linear(s, p + ".layers.1", linear(s, p + ".layers.0", x).cwiseMax(0.0));
}

Vec layer_norm(const ad::ParameterStore<double>& s, const std::string& p, const Vec& x) {
  const double mu = x.mean();
  const double var = (x.array() - mu).square().mean();
  const Vec n = (x.array() - mu) / std::sqrt(var + 1e-5);
  return n.cwiseProduct(s.at(p + ".weight").value.row(0).transpose()) + s.at(p + ".bias").value.row(0).transpose();
}

Vec row(const RowMatrix<double>& m, Index i) { return m.row(i).transpose(); }

// Edge geometry [dx, dy, dist] of j -> i.
Vec geometry(const Coordinates& cs, Index j, const Coordinates& cd, Index i) {
  const double dx = cs(j, 0) - cd(i, 0), dy = cs(j, 1) - cd(i, 1);
  return (Vec(3) << dx, dy, std::sqrt(dx * dx + dy * dy)).finished();
}

// The contribution of relation R to destination i under HeteroConv's definition (Mlp messages).
template <class R, class G>
Vec relation_term(const ad::ParameterStore<double>& s, const G& g, Index i, Aggregation agg, const std::string& name) {
  const auto& e = g.template edges<R>();
  const auto& src = g.template nodes<typename R::Src>();
  const auto& dst = g.template nodes<typename R::Dst>();
  std::vector<Vec> msgs;
  for (Index k = 0; k < e.num_edges(); ++k) {
    if (e.dst()[static_cast<std::size_t>(k)] != i) continue;
    const Index j = e.src()[static_cast<std::size_t>(k)];
    const Vec xi = row(dst.features(), i), xj = row(src.features(), j);
    const Vec geo = geometry(src.coordinates(), j, dst.coordinates(), i);
    Vec in(xi.size() + xj.size() + 3);
    in << xi, xj, geo;
    msgs.push_back(mlp(s, "conv.message." + name, in));
  }
  if (msgs.empty()) return Vec::Zero(s.at("conv.update." + name + ".layers.1.bias").value.cols());
  Vec a = msgs[0];
  if (agg == Aggregation::Max) {
    for (const Vec& m : msgs) a = a.cwiseMax(m);
  } else if (agg == Aggregation::Softmax) {
    std::vector<double> w;
    double mx = -1e300, den = 0;
    for (const Vec& m : msgs) w.push_back((s.at("conv.attention." + name + ".weight").value * m)(0));
    for (double v : w) mx = std::max(mx, v);
    for (double& v : w) den += (v = std::exp(v - mx));
    a.setZero();
    for (std::size_t k = 0; k < msgs.size(); ++k) a += w[k] / den * msgs[k];
  } else {
    for (std::size_t k = 1; k < msgs.size(); ++k) a += msgs[k];
    if (agg == Aggregation::Mean) a /= static_cast<double>(msgs.size());
  }
  return mlp(s, "conv.update." + name, a);
}

mp::HeteroConvOptions scene_options(Aggregation agg, Index fa, Index fl, Index out) {
  mp::HeteroConvOptions o;
  o.in_dims = {fa, fl};
  o.out_dim = out;
  o.message_dim = 5;
  o.hidden = 6;
  o.relation.aggregation = agg;
  return o;
}

double max_abs(const RowMatrix<double>& a) { return a.size() == 0 ? 0.0 : a.cwiseAbs().maxCoeff(); }

}  // namespace

TEST_CASE("HeteroConv matches a per-node brute force for every aggregation, isolated agents get g(x) only") {
  const Index na = 6, nl = 5, fa = 3, fl = 2, out = 4;
  for (Aggregation agg : {Aggregation::Sum, Aggregation::Mean, Aggregation::Max, Aggregation::Softmax}) {
    for (Index lane_edges : {0, 9}) {
      CAPTURE(mp::aggregation_name(agg));
      CAPTURE(lane_edges);
      const auto g = scene_graph<double>(na, nl, fa, fl, lane_edges, 11, /*isolated=*/2);
      ad::ParameterStore<double> store;
      nn::Rng rng(1);
      const mp::HeteroConv<Scene, double> conv(store, "conv", scene_options(agg, fa, fl, out), rng);
      ad::Tape<double> tape;
      const auto z = conv.forward(tape, g, mp::input_features(tape, g));
      const RowMatrix<double>& za = z.get<Agent>().value();
      const RowMatrix<double>& zl = z.get<Lane>().value();
      REQUIRE(za.rows() == na);
      REQUIRE(za.cols() == out);
      for (Index i = 0; i < na; ++i) {
        Vec want = mlp(store, "conv.self.agent", row(g.nodes<Agent>().features(), i));
        want += relation_term<AgentNear>(store, g, i, agg, "agent__near__agent");
        want += relation_term<LaneToAgent>(store, g, i, agg, "lane__on__agent");
        CHECK(max_abs(za.row(i).transpose() - want) < 1e-12);
      }
      // The isolated agent: exactly its self term, although f_r(0) != 0.
      CHECK(max_abs(za.row(2).transpose() - mlp(store, "conv.self.agent", row(g.nodes<Agent>().features(), 2))) == 0.0);
      for (Index l = 0; l < nl; ++l) {
        Vec want = mlp(store, "conv.self.lane", row(g.nodes<Lane>().features(), l));
        want += relation_term<LaneNext>(store, g, l, agg, "lane__next__lane");
        CHECK(max_abs(zl.row(l).transpose() - want) < 1e-12);
      }
    }
  }
}

TEST_CASE("HeteroConv: the fused SourceLinear path equals W x_j + b messages aggregated edge by edge") {
  const auto g = scene_graph<double>(7, 4, 3, 3, 10, 21, 1);
  for (Aggregation agg : {Aggregation::Sum, Aggregation::Mean, Aggregation::Max, Aggregation::Softmax}) {
    CAPTURE(mp::aggregation_name(agg));
    auto o = scene_options(agg, 3, 3, 4);
    o.relation.message = mp::MessageKind::SourceLinear;
    ad::ParameterStore<double> store;
    nn::Rng rng(2);
    const mp::HeteroConv<Scene, double> conv(store, "conv", o, rng);
    ad::Tape<double> tape;
    const RowMatrix<double> za = conv.forward(tape, g, mp::input_features(tape, g)).get<Agent>().value();
    const auto& e = g.edges<AgentNear>();
    for (Index i = 0; i < 7; ++i) {
      std::vector<Vec> msgs;
      for (Index k = 0; k < e.num_edges(); ++k)
        if (e.dst()[static_cast<std::size_t>(k)] == i)
          msgs.push_back(linear(store, "conv.message.agent__near__agent",
                                row(g.nodes<Agent>().features(), e.src()[static_cast<std::size_t>(k)])));
      // Check only the agent-agent part: subtract the self and lane terms computed the same way.
      Vec rest = mlp(store, "conv.self.agent", row(g.nodes<Agent>().features(), i));
      const auto& le = g.edges<LaneToAgent>();
      std::vector<Vec> lane_msgs;
      for (Index k = 0; k < le.num_edges(); ++k)
        if (le.dst()[static_cast<std::size_t>(k)] == i)
          lane_msgs.push_back(linear(store, "conv.message.lane__on__agent",
                                     row(g.nodes<Lane>().features(), le.src()[static_cast<std::size_t>(k)])));
      auto reduce = [&](const std::vector<Vec>& m, const std::string& name) -> Vec {
        if (m.empty()) return Vec::Zero(4);
        Vec a = m[0];
        if (agg == Aggregation::Max)
          for (const Vec& v : m) a = a.cwiseMax(v);
        else if (agg == Aggregation::Softmax) {
          std::vector<double> w;
          double den = 0;
          for (const Vec& v : m) w.push_back(std::exp((store.at("conv.attention." + name + ".weight").value * v)(0)));
          for (double x : w) den += x;
          a.setZero();
          for (std::size_t k = 0; k < m.size(); ++k) a += w[k] / den * m[k];
        } else {
          for (std::size_t k = 1; k < m.size(); ++k) a += m[k];
          if (agg == Aggregation::Mean) a /= static_cast<double>(m.size());
        }
        return mlp(store, "conv.update." + name, a);
      };
      const Vec want = rest + reduce(msgs, "agent__near__agent") + reduce(lane_msgs, "lane__on__agent");
      CHECK(max_abs(za.row(i).transpose() - want) < 1e-12);
    }
  }
}

TEST_CASE("HeteroConv passes check_gradients: every aggregation, 0 edges, isolated nodes, one type/relation") {
  for (Aggregation agg : {Aggregation::Sum, Aggregation::Mean, Aggregation::Max, Aggregation::Softmax}) {
    for (mp::MessageKind kind : {mp::MessageKind::Mlp, mp::MessageKind::SourceLinear}) {
      CAPTURE(mp::aggregation_name(agg));
      CAPTURE(static_cast<int>(kind));
      const auto g = scene_graph<double>(4, 3, 2, 3, 0, 31, 3);
      ad::ParameterStore<double> store;
      nn::Rng rng(4);
      auto o = scene_options(agg, 2, 3, 3);
      o.relation.message = kind;
      const mp::HeteroConv<Scene, double> conv(store, "conv", o, rng);
      const auto r = ad::check_gradients(
          [&](ad::Tape<double>& t, const std::vector<ad::Var<double>>& in) {
            mp::NodeFeatures<Scene, double> x;
            x.get<Agent>() = in[0];
            x.get<Lane>() = in[1];
            const auto z = conv.forward(t, g, x);
            return ad::concat_rows(std::vector<ad::Var<double>>{z.get<Agent>(), z.get<Lane>()});
          },
          {g.nodes<Agent>().features(), g.nodes<Lane>().features()}, &store);
      CHECK_MESSAGE(r.ok, r.report);
    }
  }
  // One node type, one relation, a graph without any edge.
  HeteroGraph<Homo, double> g;
  std::mt19937_64 rng(9);
  g.set_nodes<Agent>(NodeStore<double>::with_coordinates(random_coords(3, rng), random_matrix<double>(3, 2, rng)));
  ad::ParameterStore<double> store;
  nn::Rng init(5);
  mp::HeteroConvOptions o;
  o.in_dims = {2};
  o.out_dim = 2;
  const mp::HeteroConv<Homo, double> conv(store, "conv", o, init);
  for (int with_edges = 0; with_edges < 2; ++with_edges) {
    if (with_edges) g.set_edges<AgentNear>(random_edges<double>(3, 3, 4, rng));
    const auto r = ad::check_gradients(
        [&](ad::Tape<double>& t, const std::vector<ad::Var<double>>& in) {
          mp::NodeFeatures<Homo, double> x;
          x.get<Agent>() = in[0];
          return conv.forward(t, g, x).get<Agent>();
        },
        {g.nodes<Agent>().features()}, &store);
    CHECK_MESSAGE(r.ok, r.report);
  }
}

TEST_CASE("HeteroConv rejects mismatching feature widths and edge attributes") {
  const auto g = scene_graph<double>(3, 2, 2, 2, 2, 41);
  ad::ParameterStore<double> store;
  nn::Rng rng(6);
  const mp::HeteroConv<Scene, double> conv(store, "conv", scene_options(Aggregation::Max, 3, 2, 2), rng);
  ad::Tape<double> tape;
  CHECK_THROWS_WITH_AS(conv.forward(tape, g, mp::input_features(tape, g)),
                       doctest::Contains("features of node type agent have 2 columns, expected 3"), Error);
  auto bad = scene_options(Aggregation::Max, 2, 2, 2);
  bad.in_dims = {2};
  using Conv = mp::HeteroConv<Scene, double>;
  CHECK_THROWS_AS(Conv(store, "other", bad, rng), Error);
}

// ---- graph Transformer

namespace {

// Brute force of GraphTransformerLayer<Scene, Agent> for destination i.
Vec transformer_oracle(const ad::ParameterStore<double>& s, const HeteroGraph<Scene, double>& g, Index i, Index heads) {
  const auto& agents = g.nodes<Agent>();
  const auto& lanes = g.nodes<Lane>();
  const Vec xi = row(agents.features(), i);
  const Index d = xi.size(), dh = d / heads;
  struct In {
    Vec k, v;
  };
  std::vector<In> in;
  auto add = [&](const Vec& xj, const Vec& geo, Index type) {
    const Vec k = linear(s, "gt.key", xj) + linear(s, "gt.key_position", geo, false) +
                  s.at("gt.key_type").value.row(type).transpose();
    const Vec v = linear(s, "gt.value", xj) + linear(s, "gt.value_position", geo, false) +
                  s.at("gt.value_type").value.row(type).transpose();
    in.push_back({k, v});
  };
  const auto& near = g.edges<AgentNear>();
  for (Index k = 0; k < near.num_edges(); ++k)
    if (near.dst()[static_cast<std::size_t>(k)] == i) {
      const Index j = near.src()[static_cast<std::size_t>(k)];
      add(row(agents.features(), j), geometry(agents.coordinates(), j, agents.coordinates(), i), 0);
    }
  const auto& on = g.edges<LaneToAgent>();
  for (Index k = 0; k < on.num_edges(); ++k)
    if (on.dst()[static_cast<std::size_t>(k)] == i) {
      const Index j = on.src()[static_cast<std::size_t>(k)];
      add(row(lanes.features(), j), geometry(lanes.coordinates(), j, agents.coordinates(), i), 1);
    }
  add(xi, Vec::Zero(3), 2);  // self-loop
  const Vec q = linear(s, "gt.query", xi);
  Vec att = Vec::Zero(d);
  for (Index h = 0; h < heads; ++h) {
    std::vector<double> w;
    double mx = -1e300, den = 0;
    for (const In& e : in) w.push_back(q.segment(h * dh, dh).dot(e.k.segment(h * dh, dh)) / std::sqrt(double(dh)));
    for (double x : w) mx = std::max(mx, x);
    for (double& x : w) den += (x = std::exp(x - mx));
    for (std::size_t k = 0; k < in.size(); ++k) att.segment(h * dh, dh) += w[k] / den * in[k].v.segment(h * dh, dh);
  }
  const Vec u = layer_norm(s, "gt.norm1", xi + linear(s, "gt.out", att));
  return layer_norm(s, "gt.norm2", u + mlp(s, "gt.ff", u));
}

}  // namespace

TEST_CASE("GraphTransformerLayer: one softmax over all in-edges across relations, matches a brute force") {
  const Index d = 4, heads = 2;
  const auto g = scene_graph<double>(5, 4, d, d, 7, 51, /*isolated=*/1);
  ad::ParameterStore<double> store;
  nn::Rng rng(7);
  const mp::GraphTransformerLayer<Scene, Agent, double> gt(store, "gt", {.d_model = d, .heads = heads, .ff_dim = 6},
                                                           rng);
  ad::Tape<double> tape;
  const auto x = mp::input_features(tape, g);
  const auto y = gt.forward(tape, g, x);
  CHECK(y.get<Lane>().id == x.get<Lane>().id);  // other node types pass through
  for (Index i = 0; i < 5; ++i)
    CHECK(max_abs(y.get<Agent>().value().row(i).transpose() - transformer_oracle(store, g, i, heads)) < 1e-12);
}

TEST_CASE("GraphTransformerLayer passes check_gradients, with and without self-loops and edges") {
  const Index d = 4;
  for (int self = 0; self < 2; ++self) {
    for (Index lane_edges : {0, 6}) {
      CAPTURE(self);
      CAPTURE(lane_edges);
      const auto g = scene_graph<double>(4, 3, d, d, lane_edges, 61, 2);
      ad::ParameterStore<double> store;
      nn::Rng rng(8);
      const mp::GraphTransformerLayer<Scene, Agent, double> gt(
          store, "gt", {.d_model = d, .heads = 2, .ff_dim = 5, .self_loops = self == 1}, rng);
      const auto r = ad::check_gradients(
          [&](ad::Tape<double>& t, const std::vector<ad::Var<double>>& in) {
            mp::NodeFeatures<Scene, double> x;
            x.get<Agent>() = in[0];
            x.get<Lane>() = in[1];
            return gt.forward(t, g, x).get<Agent>();
          },
          {g.nodes<Agent>().features(), g.nodes<Lane>().features()}, &store);
      CHECK_MESSAGE(r.ok, r.report);
    }
  }
}
