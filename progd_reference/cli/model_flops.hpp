#pragma once
// The floating-point work of one ProgD forward pass, counted from the sizes of a batch and of the decoder
// snapshots it built (progd bench reports GFLOP/s from it). Counts 2 flops per multiply-add of every matrix
// product (Linear layers, attention scores and weighted sums, per-edge message layers), which is where the
// model's time goes; elementwise work, LayerNorm and softmax are left out. Messages follow the model's split form
// (first message layer once per node for the node terms, per edge for the geometry) on the rows HeteroConv runs
// them on: the update MLP f_r on the destinations with an in-edge of r, and the sender term of a type that is not
// updated (the decoder's lanes) on the rows some edge reads; every other node term on every row. The FusionGCN's
// last layer on the rows the decoder reads (Model::forward): g_T's second layer on them, per relation the
// in-edges of those rows. Also the edge counts of those graphs, so that a scaling run can tell the model's growth
// from the scene's.
#include <algorithm>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "progd/model.hpp"

namespace progd::cli {

namespace detail {

// A 2-layer MLP in -> hidden -> out on `rows` rows.
inline double mlp_flops(double rows, double in, double hidden, double out) { return 2 * rows * (in * hidden + hidden * out); }

// Destinations of a relation with at least one in-edge.
template <class Scalar>
double touched_destinations(const dyngraph::RelationStore<Scalar>& r) {
  double n = 0;
  for (dyngraph::Index d = 0; d < r.num_dst(); ++d) n += r.in_degree(d) > 0 ? 1 : 0;
  return n;
}

// Distinct sources of a relation's edges.
template <class Scalar>
double read_sources(const dyngraph::RelationStore<Scalar>& r) {
  std::vector<char> read(static_cast<std::size_t>(r.num_src()), 0);
  for (dyngraph::Index j : r.src()) read[static_cast<std::size_t>(j)] = 1;
  return static_cast<double>(std::count(read.begin(), read.end(), 1));
}

// One HeteroConv relation `r` of width d: the receiver term on `receiver_rows` rows, the sender term on
// `sender_rows` rows, the per-edge layers, and its update MLP on the destinations with an in-edge.
template <class Scalar>
double relation_flops(const dyngraph::RelationStore<Scalar>& r, double receiver_rows, double sender_rows, double d) {
  const double edges = static_cast<double>(r.num_edges());
  if (edges == 0) return 0;
  return 2 * (receiver_rows * d * d + sender_rows * d * d + edges * 3 * d + edges * d * d) +
         mlp_flops(touched_destinations(r), d, d, d);
}

// A graph Transformer layer over n destinations, `senders` sender nodes and `edges` in-edges (self-loops added).
inline double graph_transformer_flops(double n, double senders, double edges, double d, double ff) {
  const double e = edges + n;
  return 2 * (n * d * d + 2 * senders * d * d + 2 * e * 3 * d + 2 * e * d + n * d * d) + mlp_flops(n, d, ff, d);
}

// A Transformer encoder layer over `sequences` sequences of `length` tokens.
inline double encoder_layer_flops(double sequences, double length, double d, double ff) {
  const double tokens = sequences * length;
  return 2 * (tokens * 4 * d * d + 2 * sequences * length * length * d) + mlp_flops(tokens, d, ff, d);
}

template <class Schema, class Scalar>
double total_edges(const dyngraph::HeteroGraph<Schema, Scalar>& g) {
  double e = 0;
  Schema::for_each_relation([&](auto tag) { e += static_cast<double>(g.template edges<typename decltype(tag)::type>().num_edges()); });
  return e;
}

// {"relation name": edges, ...} of a range of graphs of one schema, each relation's edges summed over them.
template <class Schema, class Graphs>
std::string relation_edges_json(const Graphs& graphs) {
  std::string out = "{";
  Schema::for_each_relation([&](auto tag) {
    using R = typename decltype(tag)::type;
    long long e = 0;
    for (const auto& g : graphs) e += static_cast<long long>(g.template edges<R>().num_edges());
    out += (out.size() > 1 ? ", \"" : "\"") + R::name() + "\": " + std::to_string(e);
  });
  return out + "}";
}

}  // namespace detail

/// Flops of a forward pass of a model with config `c` on batch `b`, whose decoder recorded `snapshots`
/// (DecoderOutputs::snapshots of a forward with record_snapshots).
inline double forward_flops(const Config& c, const SceneBatch<float>& b,
                            const dyngraph::SnapshotSequence<DecoderSchema, float>& snapshots) {
  using namespace detail;
  const double d = static_cast<double>(c.hidden), N = static_cast<double>(b.num_agents());
  const double L = static_cast<double>(b.num_lanes()), Q = static_cast<double>(b.polyline_offsets.back());
  const double T = static_cast<double>(c.observed_steps), Tf = static_cast<double>(c.future_steps);
  const double tau = static_cast<double>(c.steps_per_snapshot), R = static_cast<double>(b.replication.num_rows());
  double f = mlp_flops(N * T, dyngraph::forecast::kAgentStepFeatureCount, d, d);
  f += static_cast<double>(c.agent_encoder.layers) * encoder_layer_flops(N, T, d, static_cast<double>(c.agent_encoder.feedforward));
  const double ff = static_cast<double>(c.road_gcn.feedforward);
  f += mlp_flops(L, dyngraph::forecast::kLaneNodeFeatureCount, d, d) + 2 * L * 2 * d * d;
  f += 3 * graph_transformer_flops(L, L, total_edges(b.lane_graph), d, ff);
  f += graph_transformer_flops(Q, Q, total_edges(b.polyline_graph), d, ff);
  const auto& g = b.fusion_graph;
  // One fusion layer whose outputs are read on `read`'s rows: g_T's first layer on every row, its second on the
  // read rows, each relation on the in-edges of its destinations' read rows (node terms on every row).
  const auto fusion_layer = [&](const FusionReadRows& read) {
    const auto in = [](const dyngraph::RelationStore<float>& edges, const std::optional<std::span<const Index>>& rows) {
      return rows ? dyngraph::mp::in_edges_of_rows(edges, *rows).edges : edges;
    };
    const auto out_rows = [](const std::optional<std::span<const Index>>& rows, double all) {
      return rows ? static_cast<double>(rows->size()) : all;
    };
    return 2 * (N + L) * d * d + 2 * (out_rows(read.agents, N) + out_rows(read.lanes, L)) * d * d +
           relation_flops(in(g.edges<AgentToAgent>(), read.agents), N, N, d) +
           relation_flops(in(g.edges<LaneToAgent>(), read.agents), N, L, d) +
           relation_flops(in(g.edges<AgentToLane>(), read.lanes), L, N, d) +
           relation_flops(in(g.edges<LanePredecessor>(), read.lanes), L, L, d) +
           relation_flops(in(g.edges<LaneSuccessor>(), read.lanes), L, L, d) +
           relation_flops(in(g.edges<LaneLeft>(), read.lanes), L, L, d) +
           relation_flops(in(g.edges<LaneRight>(), read.lanes), L, L, d);
  };
  const std::vector<Index> read_lanes = decoder_read_lanes(b.replicated_candidates, b.num_lanes(), c.decoder);
  f += static_cast<double>(c.fusion.layers - 1) * fusion_layer({}) +
       fusion_layer({.agents = b.targets, .lanes = read_lanes});
  if (c.decoder.temporal_module)
    f += 2 * R * d * Tf * d + encoder_layer_flops(R, Tf, d, static_cast<double>(c.decoder.feedforward));
  f += mlp_flops(R * Tf, d, d, 2);
  const double P = static_cast<double>(c.num_snapshots());
  f += P * (2 * R * tau * d * d + 2 * R * (2 * d * d + d * 2 * tau));  // enter + joint head
  if (c.decoder.multiscale) f += P * (mlp_flops(R, d, d, 4) + mlp_flops(R, 4, d, d));
  for (const auto& snap : snapshots) {  // one HeteroConv per recorded graph (G_p: coarse layer, G'_p: refine layer)
    const auto& lanes = snap.edges<LaneToAgent>();  // the lanes only send: their product runs on the rows read
    f += mlp_flops(R, d, d, d) + relation_flops(snap.edges<AgentToAgent>(), R, R, d) +
         relation_flops(lanes, R, read_sources(lanes), d);
  }
  return f + mlp_flops(static_cast<double>(b.num_scenarios() * c.modes), d, d, 1);
}

/// The edges of the graphs a forward pass of batch `b` runs on, as one JSON object: per relation for the lane
/// graph, the polyline graph and the fusion graph, and per relation summed over the decoder's `snapshots`.
inline std::string edge_counts_json(const SceneBatch<float>& b,
                                    const dyngraph::SnapshotSequence<DecoderSchema, float>& snapshots) {
  using detail::relation_edges_json;
  const auto one = [](const auto& g) { return std::span(&g, 1); };
  return "{\"lane_graph\": " + relation_edges_json<LaneSchema>(one(b.lane_graph)) +
         ", \"polyline_graph\": " + relation_edges_json<PolylineSchema>(one(b.polyline_graph)) +
         ", \"fusion_graph\": " + relation_edges_json<FusionSchema>(one(b.fusion_graph)) +
         ", \"decoder_snapshots\": " + relation_edges_json<DecoderSchema>(snapshots) + "}";
}

}  // namespace progd::cli
