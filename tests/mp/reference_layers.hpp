#pragma once
// Reference forms of the message-passing layers that do the per-edge work the straightforward way, reading the
// parameters a layer registered in its store: HeteroConv with the first message layer on the E x
// (in_dst + in_src + 3 + A) concatenation [x_i, x_j, geometry, edge attributes], and GraphTransformerLayer with
// W_k and W_v applied to gathered per-edge sender rows. The parity tests (tests/mp/test_parity.cpp) and the
// benchmark (bench/bench_message_passing.cpp) compare the layers against them; the library keeps only the
// split forms.
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "dyngraph/autodiff.hpp"
#include "dyngraph/mp.hpp"

namespace mp_reference {

using dyngraph::HeteroGraph;
using dyngraph::Index;
using dyngraph::RelationStore;
using dyngraph::RowMatrix;
namespace ad = dyngraph::ad;
namespace mp = dyngraph::mp;

// x W^T + b of the Linear registered under `name` (b only if it has one).
template <class Scalar>
ad::Var<Scalar> linear(ad::Tape<Scalar>& t, ad::ParameterStore<Scalar>& s, const std::string& name,
                       ad::Var<Scalar> x) {
  const ad::Var<Scalar> w = t.param(s.at(name + ".weight"));
  ad::Parameter<Scalar>* b = s.find(name + ".bias");
  return b == nullptr ? ad::linear(x, w) : ad::linear(x, w, t.param(*b));
}

// The 2-layer ReLU MLP registered under `name`.
template <class Scalar>
ad::Var<Scalar> mlp(ad::Tape<Scalar>& t, ad::ParameterStore<Scalar>& s, const std::string& name, ad::Var<Scalar> x) {
  return linear(t, s, name + ".layers.1", ad::relu(linear(t, s, name + ".layers.0", x)));
}

// HeteroConv<Schema>(store, prefix, o) on g, with concatenated message inputs. `o` must be the layer's resolved
// options (conv.options()).
template <class Schema, class Scalar>
mp::NodeFeatures<Schema, Scalar> hetero_conv(ad::Tape<Scalar>& t, ad::ParameterStore<Scalar>& s,
                                             const std::string& prefix, const mp::HeteroConvOptions& o,
                                             const HeteroGraph<Schema, Scalar>& g,
                                             const mp::NodeFeatures<Schema, Scalar>& x) {
  const auto meta = Schema::metadata();
  std::array<std::vector<ad::Var<Scalar>>, Schema::num_node_types> terms;
  for (std::size_t k = 0; k < Schema::num_node_types; ++k)
    if (o.updated_types[k]) terms[k].push_back(mlp(t, s, prefix + ".self." + meta.node_types[k], x.at(k)));
  std::size_t r = 0;
  Schema::for_each_relation([&](auto tag) {
    using R = typename decltype(tag)::type;
    constexpr std::size_t si = Schema::template node_index<typename R::Src>();
    constexpr std::size_t di = Schema::template node_index<typename R::Dst>();
    const mp::RelationOptions& ro = o.relations[r++];
    const RelationStore<Scalar>& e = g.template edges<R>();
    if (e.num_edges() == 0) return;
    const std::string name = mp::parameter_safe_name(R::name());
    ad::Var<Scalar> msg;
    if (ro.message == mp::MessageKind::Mlp) {
      std::vector<ad::Var<Scalar>> parts{ad::gather_rows(x.at(di), e.dst()), ad::gather_rows(x.at(si), e.src()),
                                         t.constant(mp::edge_geometry<R>(g, o.relative_frame, o.position_scale))};
      if (ro.edge_attr_dim > 0) parts.push_back(t.constant(e.edge_attr()));
      msg = mlp(t, s, prefix + ".message." + name, ad::concat_cols(parts));
    } else {
      msg = linear(t, s, prefix + ".message." + name, ad::gather_rows(x.at(si), e.src()));
    }
    const Index nd = e.num_dst();
    ad::Var<Scalar> agg;
    switch (ro.aggregation) {
      case mp::Aggregation::Sum:
        agg = ad::scatter_add_rows(msg, e.dst(), nd);
        break;
      case mp::Aggregation::Mean:
        agg = ad::scatter_mean_rows(msg, e.dst(), nd);
        break;
      case mp::Aggregation::Max:
        agg = ad::scatter_max_rows(msg, e.dst(), nd);
        break;
      case mp::Aggregation::Softmax: {
        const auto alpha = ad::segment_softmax(linear(t, s, prefix + ".attention." + name, msg), e.dst(), nd);
        agg = ad::scatter_add_rows(ad::mul(msg, alpha), e.dst(), nd);
        break;
      }
    }
    terms[di].push_back(
        ad::mul(mlp(t, s, prefix + ".update." + name, agg), t.constant(mp::has_in_edges(e))));
  });
  mp::NodeFeatures<Schema, Scalar> out;
  for (std::size_t k = 0; k < Schema::num_node_types; ++k) {
    out.at(k) = terms[k].empty() ? x.at(k) : terms[k][0];
    for (std::size_t q = 1; q < terms[k].size(); ++q) out.at(k) = ad::add(out.at(k), terms[k][q]);
  }
  return out;
}

// LayerNorm registered under `name` (eps 1e-5, as nn::LayerNorm).
template <class Scalar>
ad::Var<Scalar> layer_norm(ad::Tape<Scalar>& t, ad::ParameterStore<Scalar>& s, const std::string& name,
                           ad::Var<Scalar> x) {
  return ad::layer_norm(x, t.param(s.at(name + ".weight")), t.param(s.at(name + ".bias")));
}

// GraphTransformerLayer<Schema, Dst>(store, prefix, o) on g, with keys and values projected per edge.
template <class Schema, class Dst, class Scalar>
mp::NodeFeatures<Schema, Scalar> graph_transformer(ad::Tape<Scalar>& t, ad::ParameterStore<Scalar>& s,
                                                   const std::string& prefix, const mp::GraphTransformerOptions& o,
                                                   const HeteroGraph<Schema, Scalar>& g,
                                                   const mp::NodeFeatures<Schema, Scalar>& x) {
  constexpr std::size_t di = Schema::template node_index<Dst>();
  const ad::Var<Scalar> xd = x.at(di);
  const Index n = xd.rows(), d = o.d_model, dh = d / o.heads;
  const ad::Var<Scalar> ktype = t.param(s.at(prefix + ".key_type")), vtype = t.param(s.at(prefix + ".value_type"));
  std::vector<ad::Var<Scalar>> keys, values;
  std::vector<Index> dst;
  Index type = 0;
  auto add_edges = [&](ad::Var<Scalar> xs, std::span<const Index> src, std::span<const Index> to,
                       RowMatrix<Scalar> geometry) {
    const ad::Var<Scalar> rows = ad::gather_rows(xs, src), p = t.constant(std::move(geometry));
    keys.push_back(ad::add(ad::add(linear(t, s, prefix + ".key", rows), linear(t, s, prefix + ".key_position", p)),
                           ad::slice_rows(ktype, type, 1)));
    values.push_back(ad::add(
        ad::add(linear(t, s, prefix + ".value", rows), linear(t, s, prefix + ".value_position", p)),
        ad::slice_rows(vtype, type, 1)));
    dst.insert(dst.end(), to.begin(), to.end());
  };
  Schema::for_each_relation([&](auto tag) {
    using R = typename decltype(tag)::type;
    if constexpr (std::is_same_v<typename R::Dst, Dst>) {
      const RelationStore<Scalar>& e = g.template edges<R>();
      if (e.num_edges() > 0)
        add_edges(x.at(Schema::template node_index<typename R::Src>()), e.src(), e.dst(),
                  mp::edge_geometry<R>(g, o.relative_frame, o.position_scale));
      ++type;
    }
  });
  std::vector<Index> self(static_cast<std::size_t>(n));
  for (Index i = 0; i < n; ++i) self[static_cast<std::size_t>(i)] = i;
  if (o.self_loops && n > 0) add_edges(xd, self, self, RowMatrix<Scalar>::Zero(n, 3));
  RowMatrix<Scalar> head_sum = RowMatrix<Scalar>::Zero(d, o.heads);
  for (Index c = 0; c < d; ++c) head_sum(c, c / dh) = Scalar(1);
  ad::Var<Scalar> attended = t.constant(RowMatrix<Scalar>::Zero(n, d));
  if (!dst.empty()) {
    const auto q = ad::gather_rows(linear(t, s, prefix + ".query", xd), dst);
    const auto scores = ad::scale(ad::matmul(ad::mul(q, ad::concat_rows(keys)), t.constant(head_sum)),
                                  Scalar(1) / std::sqrt(static_cast<Scalar>(dh)));
    const auto alpha = ad::segment_softmax(scores, dst, n);
    attended = ad::scatter_add_rows(
        ad::mul(ad::concat_rows(values), ad::matmul(alpha, t.constant(RowMatrix<Scalar>(head_sum.transpose())))),
        dst, n);
  }
  const auto u = layer_norm(t, s, prefix + ".norm1", ad::add(xd, linear(t, s, prefix + ".out", attended)));
  mp::NodeFeatures<Schema, Scalar> y = x;
  y.at(di) = layer_norm(t, s, prefix + ".norm2", ad::add(u, mlp(t, s, prefix + ".ff", u)));
  return y;
}

}  // namespace mp_reference
