#pragma once
/// \file
/// `HeteroConv`: the generic heterogeneous message-passing operator over any schema (ProgD's Eq. hgcn,
/// generalised). For every node type T with features x (N_T x in_T):
///
///     z_i = g_T(x_i) + sum over relations r into T of  mask_r(i) * f_r( AGG_r over j in N_r(i) of m_r(e) )
///
///   m_r(e)  message of edge e = (j -> i). MessageKind::Mlp (default): a 2-layer MLP on
///           [x_i, x_j, dx, dy, |c_j - c_i|, edge attributes] with (dx, dy) = c_j - c_i (map frame) or
///           R_i (c_j - c_i) (RelativeFrame::receiver: rotated into i's `heading` attribute), the three geometry
///           columns divided by `position_scale` (metres per unit; the graph itself stays in metres). The first
///           layer runs split by columns of its weight W = [W_i | W_j | W_r]: x W_i^T once per destination node
///           and x W_j^T once per source node, gathered and added per edge, plus
///           [geometry, edge attributes] W_r^T + b per edge, with the ReLU, in one ad::relu_gather_add_blocks node;
///           the same function as the concatenation, with
///           O(N d h) instead of O(E d h) work for the node terms. The node terms of every relation that reads
///           a type's features and g_T's first layer are one ad::linear_blocks node per type (one tape node,
///           no copies of weight slices; the relation terms and g_T read its column blocks). MessageKind::SourceLinear: W_r x_j + b_r (no
///           receiver or geometry terms, no edge attributes), which runs the fused kernel (aggregate_neighbors)
///           for sum, mean and max: no E x F matrix is built.
///   AGG_r   sum, mean (divides by the number of messages received), max, or softmax attention
///           (score a_r . m_r(e), softmax over i's in-edges of r, weighted sum of the messages).
///   f_r     a 2-layer MLP message_dim -> hidden -> out_dim; g_T a 2-layer MLP in_T -> hidden -> out_dim.
///   mask_r  1 if i has at least one in-edge of r, else 0: a relation without an incoming edge contributes
///           exactly 0 (f_r(0) would not be 0).
///
/// What runs on which rows. g_T and the receiver terms x_dst W_i^T run on every node of their type. AGG_r and
/// f_r run on the destinations with at least one in-edge of r only: when some destination has none, the
/// aggregation writes into the compact index space of the destinations that have one (the edges' destination
/// ids renumbered) and ad::scatter_add_rows places f_r's rows at their ids among zeros, which is mask_r; when every
/// destination has one, f_r runs on all rows as they are. So the terms are summed without masks (ad::add_n). A
/// type that is not updated only sends: its product (the sender terms x_src W_j^T of its Mlp relations) runs on
/// the rows some of those relations' edges read (gathered by ad::gather_rows, the edges' source ids renumbered
/// for the per-edge gather), unless they read every row; a SourceLinear message reads all of x_src. The same
/// function as the per-row form with the mask; in float some entries round differently from it, as the
/// products have other row counts (tests/mp/test_parity.cpp and the torch twin bound the difference).
///
/// Read rows. forward(tape, g, x, read) takes, per updated node type, the rows whose outputs the caller reads
/// (std::nullopt: every row). A type given rows gets a COMPACT output: rows.size() x out_dim, row k being z of
/// node rows[k] (any order, distinct rows). For it only what those rows need runs: g_T's second layer on the
/// rows, and per relation into it the in-edges of the rows only (in_edges_of_rows: their per-edge message
/// layers, geometry and attributes), AGG_r and f_r on the rows. The first-layer product of the type
/// (ad::linear_blocks) still runs on every row, as its sender blocks feed the other relations; the rows it
/// sends to are whatever the other relations' edges read. Each read row equals the full forward's row in exact
/// arithmetic, its gradients too (tests/mp/test_parity.cpp, read rows case).
///
/// Parameter names under `prefix`: self.<type>.*, message.<relation>.* (Mlp: layers.0.weight is
/// hidden x (in_dst + in_src + 3 + edge_attr_dim), as nn::MLP names it), attention.<relation>.weight,
/// update.<relation>.* (relation names with "->" spelled "__").
/// Node types listed as updated (HeteroConvOptions::updated_types, default all) get an output z_T (types
/// without incoming relations get g_T(x) only); a type that is not updated has no self.<type> parameters, may
/// only send, and its output Var is its input Var unchanged (in_T columns, not out_dim).
/// Thread safety: forward only reads the parameters, so one layer may run on several tapes at once.
/// Compile cost: the class template on the schema only lists the schema's node types and relations (names and
/// endpoints, kept by the layer) and, in forward, the graph's stores per relation. The constructor's checks and
/// parameters (detail::build_hetero_conv) and the whole forward pass (detail::hetero_conv_forward) are Scalar
/// templates: compiled once in dyngraph::compiled with DYNGRAPH_COMPILED, else once per translation unit and
/// Scalar however many schemas it uses.

#include <array>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dyngraph/autodiff/column_blocks.hpp"
#include "dyngraph/autodiff/elementwise.hpp"
#include "dyngraph/autodiff/linalg.hpp"
#include "dyngraph/autodiff/segment.hpp"
#include "dyngraph/autodiff/shape.hpp"
#include "dyngraph/mp/aggregation.hpp"
#include "dyngraph/mp/node_features.hpp"
#include "dyngraph/nn/linear.hpp"
#include "dyngraph/nn/mlp.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::mp {

/// Message function of a relation (see the file comment).
enum class MessageKind { Mlp, SourceLinear };

struct RelationOptions {
  Aggregation aggregation = Aggregation::Max;
  MessageKind message = MessageKind::Mlp;
  /// Columns of the relation's edge_attr() fed to an Mlp message (0: none; must be 0 for SourceLinear). The
  /// relation store must have exactly this many columns (checked in forward, with or without edges).
  Index edge_attr_dim = 0;
};

struct HeteroConvOptions {
  std::vector<Index> in_dims;              ///< input features per node type, schema order
  Index out_dim = 0;                       ///< output features of every node type
  Index message_dim = 0;                   ///< width of messages (0: out_dim)
  Index hidden = 0;                        ///< hidden width of the MLPs (0: out_dim)
  RelationOptions relation;                ///< options of every relation not listed in `relations`
  std::vector<RelationOptions> relations;  ///< per relation, schema order (empty: all `relation`)
  /// Per node type, schema order: whether it gets an output transform (empty: every type). A relation into a
  /// type that is not updated is an error.
  std::vector<bool> updated_types;
  RelativeFrame relative_frame = RelativeFrame::map;  ///< frame of the message geometry (dx, dy)
  double position_scale = 1.0;                        ///< metres per unit of the geometry columns (> 0)
};

namespace detail {

/// The modules of one relation of a HeteroConv (see the file comment).
template <class Scalar>
struct HeteroConvRelation {
  std::optional<nn::Linear<Scalar>> message_first;   // Mlp: the first layer; SourceLinear: the message
  std::optional<nn::Linear<Scalar>> message_second;  // Mlp only
  std::optional<nn::Linear<Scalar>> attention;
  std::optional<nn::MLP<Scalar>> update;
};

/// The 2-layer MLP (f_r, g_T) of a HeteroConv with options `o`: in -> o.hidden -> out.
inline nn::MLPOptions hetero_conv_mlp_options(const HeteroConvOptions& o, Index in, Index out) {
  nn::MLPOptions m;
  m.in = in;
  m.hidden = o.hidden;
  m.out = out;
  m.depth = 2;
  return m;
}

// The schema-independent parts of HeteroConv, one relation at a time: Scalar templates, so that
// dyngraph::compiled compiles them once for every schema (HeteroConv itself is a template on the user's schema).

/// Registers the parameters of `relation` (R::name()) of the layer `prefix` with options `o` (message dim and
/// hidden already resolved); `dst_type` names its destination type, `dst_updated` says whether that type is
/// updated, in_dst/in_src are the input features of its destination and source types. Throws dyngraph::Error
/// for a relation into a type that is not updated and for edge attributes on a SourceLinear relation.
template <class Scalar>
HeteroConvRelation<Scalar> make_hetero_conv_relation(ad::ParameterStore<Scalar>& store, const std::string& prefix,
                                                     const std::string& relation, const RelationOptions& ro,
                                                     const HeteroConvOptions& o, const std::string& dst_type,
                                                     bool dst_updated, Index in_dst, Index in_src, nn::Rng& rng);

/// The width of a relation's edge attributes must be what its message reads: checked whenever the store has
/// edges or columns, so that a store built with a distance column fails the same way with or without edges.
/// Throws dyngraph::Error naming the layer `prefix` and the relation.
template <class Scalar>
void check_hetero_conv_edge_attributes(const RelationStore<Scalar>& edges, const RelationOptions& ro,
                                       const std::string& prefix, const std::string& relation);

/// The node terms of an Mlp message's first layer, x_dst W_i^T and x_src W_j^T (hidden columns each): column
/// blocks of the destination's and the source's ad::linear_blocks products, starting at the given columns.
/// Edge e reads the receiver's row receiver_rows[e] (dst(e), or the destination's node id when the edges are
/// in_edges_of_rows' edges, whose dst(e) is the position among the read rows) and the sender's row sender_rows[e]
/// (src(e), or its row among the read rows when the sender's product has only those).
template <class Scalar>
struct MessageNodeTerms {
  ad::Var<Scalar> receiver;
  Index receiver_col = 0;
  std::span<const Index> receiver_rows;
  ad::Var<Scalar> sender;
  Index sender_col = 0;
  std::span<const Index> sender_rows;
};

/// Throws dyngraph::Error (naming `what`) unless every entry of `rows` is in [0, n) and none repeats.
inline void check_read_rows(std::span<const Index> rows, Index n, const std::string& what) {
  std::vector<char> seen(static_cast<std::size_t>(n), 0);
  for (Index r : rows) {
    if (r < 0 || r >= n)
      dyngraph::detail::throw_message<Error>({what, ": row ", r, " is outside [0, ", n, ")"});
    if (seen[static_cast<std::size_t>(r)]++)
      dyngraph::detail::throw_message<Error>({what, ": row ", r, " is listed twice"});
  }
}

}  // namespace detail

/// The in-edges of some destinations of a relation: `edges` is a RelationStore over the destinations
/// rows[0], rows[1], ... renumbered 0, 1, ... (num_src unchanged), each one's in-edges in the order of the
/// original store, with their sources, edge_ids and edge attributes; edge_of[k] is the position of edge k in
/// the original store's CSC order (for per-edge data such as edge_geometry's rows).
template <class Scalar>
struct ReadEdges {
  RelationStore<Scalar> edges;
  std::vector<Index> edge_of;
};

/// The in-edges of the destination rows `rows` of `edges` (see ReadEdges). O(num_dst + kept edges). Throws
/// dyngraph::Error if a row is outside [0, edges.num_dst()) or listed twice.
template <class Scalar>
ReadEdges<Scalar> in_edges_of_rows(const RelationStore<Scalar>& edges, std::span<const Index> rows) {
  detail::check_read_rows(rows, edges.num_dst(), "in_edges_of_rows");
  const std::span<const Index> offsets = edges.offsets(), src = edges.src(), ids = edges.edge_ids();
  ReadEdges<Scalar> r;
  std::vector<Index> kept_offsets{0}, kept_src, kept_ids;
  for (Index d : rows) {
    for (Index e = offsets[static_cast<std::size_t>(d)]; e < offsets[static_cast<std::size_t>(d) + 1]; ++e) {
      r.edge_of.push_back(e);
      kept_src.push_back(src[static_cast<std::size_t>(e)]);
      kept_ids.push_back(ids[static_cast<std::size_t>(e)]);
    }
    kept_offsets.push_back(static_cast<Index>(r.edge_of.size()));
  }
  const RowMatrix<Scalar>& attr = edges.edge_attr();
  RowMatrix<Scalar> kept_attr(static_cast<Index>(r.edge_of.size()), attr.cols());
  for (std::size_t k = 0; k < r.edge_of.size(); ++k) kept_attr.row(static_cast<Index>(k)) = attr.row(r.edge_of[k]);
  r.edges = RelationStore<Scalar>::from_csc(edges.num_src(), static_cast<Index>(rows.size()), std::move(kept_offsets),
                                            std::move(kept_src), std::move(kept_ids), std::move(kept_attr));
  return r;
}

namespace detail {

/// The term of one relation with at least one edge for its destination type: f_r(AGG_r of m_r(e)) on the
/// segments of `segments`, segments.num_dst() x out_dim. `segments` is `edges` (one segment per destination)
/// or the same edges, in the same order, with the destinations renumbered (HeteroConv::forward passes its
/// destinations that have an in-edge); the aggregation reads its dst() and, for the fused SourceLinear kernel,
/// its CSC arrays. x_src: features of the source type (read by a SourceLinear message); node_terms and
/// geometry (the relation's edge_geometry, E x 3): read by an Mlp message, unused (may be empty) for
/// SourceLinear.
template <class Scalar>
ad::Var<Scalar> hetero_conv_relation_term(ad::Tape<Scalar>& tape, const RelationStore<Scalar>& edges,
                                          const RelationStore<Scalar>& segments, const RelationOptions& ro,
                                          const HeteroConvRelation<Scalar>& m,
                                          ad::Var<Scalar> x_src, const MessageNodeTerms<Scalar>& node_terms,
                                          const RowMatrix<Scalar>& geometry);

/// HeteroConv's constructor for any schema (see there): checks the options `o` against the schema (its node
/// types `type_names` and relations `relation_types`, schema order), resolves their defaults in place
/// (message_dim, hidden, relations, updated_types) and registers the parameters of the layer `prefix`: g_T per
/// updated type into `self` (one entry per node type), the modules of every relation into `modules`. Throws
/// dyngraph::Error as the constructor. A Scalar template, so that dyngraph::compiled compiles it once for every
/// schema.
template <class Scalar>
void build_hetero_conv(ad::ParameterStore<Scalar>& store, const std::string& prefix, HeteroConvOptions& o,
                       std::span<const std::string_view> type_names,
                       std::span<const SchemaRelation> relation_types, nn::Rng& rng,
                       std::vector<std::optional<nn::MLP<Scalar>>>& self,
                       std::vector<HeteroConvRelation<Scalar>>& modules);

/// What the forward pass reads of one relation of the graph: its edges and its source and destination node
/// stores (coordinates, the destination's heading).
template <class Scalar>
struct HeteroConvRelationInput {
  const RelationStore<Scalar>* edges = nullptr;
  const NodeStore<Scalar>* src_nodes = nullptr;
  const NodeStore<Scalar>* dst_nodes = nullptr;
};

/// HeteroConv::forward for any schema (see there): the layer `prefix` with resolved options `o`, its g_T per
/// node type (`self`, empty for types not updated) and its modules per relation (`modules`), on the relations
/// of the graph (`relations`, of types `relation_types`, schema order) and the features `x` (one Var per node
/// type, named `type_names` in errors), with the read rows per node type `read` (see the file comment; empty:
/// every row of every type). Returns one Var per node type. A Scalar template, so that dyngraph::compiled
/// compiles it once for every schema.
template <class Scalar>
std::vector<ad::Var<Scalar>> hetero_conv_forward(ad::Tape<Scalar>& tape, const std::string& prefix,
                                                 const HeteroConvOptions& o,
                                                 std::span<const std::optional<nn::MLP<Scalar>>> self,
                                                 std::span<const HeteroConvRelation<Scalar>> modules,
                                                 std::span<const SchemaRelation> relation_types,
                                                 std::span<const HeteroConvRelationInput<Scalar>> relations,
                                                 std::span<const ad::Var<Scalar>> x,
                                                 std::span<const std::optional<std::span<const Index>>> read,
                                                 std::span<const std::string_view> type_names) {
  // What the pass builds per node type. Every first layer that reads the features of one node type runs as ONE
  // product per type (ad::linear_blocks): g_T's first layer (bias and ReLU fused) and, for each Mlp relation
  // with edges, the receiver block x_dst W_i^T and the sender block x_src W_j^T of its first message layer. The
  // relation terms and g_T's second layer read the blocks of that product. A type that is not updated only
  // has sender blocks: its product runs on the rows some relation's edges read (read_rows), unless that is all.
  struct TypePass {
    std::vector<ad::WeightBlock<Scalar>> blocks;
    ad::Var<Scalar> product;     // x_T (or its read rows) times every block's weight
    std::vector<Index> columns;  // first column of each block in product
    std::vector<Index> product_row;  // per node, its row of product (-1: not read); empty: product has every row
    std::vector<ad::Var<Scalar>> terms;
  };
  // Per relation: the index of its receiver and sender blocks in its destination's and source's blocks, the
  // rows of the sender's product its edges read when that product has fewer rows than the source type, and,
  // when its destination type has read rows, the in-edges of those rows (`read`) with their receiver rows.
  struct RelationPass {
    std::size_t receiver_block = 0;
    std::size_t sender_block = 0;
    std::vector<Index> sender_rows;
    std::optional<ReadEdges<Scalar>> read;
    std::vector<Index> receiver_rows;
  };
  std::vector<TypePass> types(x.size());
  std::vector<RelationPass> rels(relations.size());
  const auto read_rows_of = [&](std::size_t t) {
    return read.empty() ? std::optional<std::span<const Index>>{} : read[t];
  };
  for (std::size_t t = 0; t < types.size(); ++t) {
    if (x[t].cols() != o.in_dims[t])
      dyngraph::detail::throw_message<Error>({"HeteroConv '", prefix, "': features of node type ", type_names[t],
                                              " have ", x[t].cols(), " columns, expected ", o.in_dims[t]});
    if (const auto rows = read_rows_of(t)) {
      if (!self[t])
        dyngraph::detail::throw_message<Error>({"HeteroConv '", prefix, "': read rows given for node type ",
                                                type_names[t], ", which is not updated"});
      check_read_rows(*rows, x[t].rows(), "HeteroConv '" + prefix + "': read rows of " + std::string(type_names[t]));
    }
    if (!self[t]) continue;
    const nn::Linear<Scalar>& first = self[t]->layer(0);
    types[t].blocks.push_back({tape.param(first.weight()), 0, tape.param(*first.bias()), true});
  }
  // The edges each relation runs on: all of them, or the in-edges of its destination type's read rows.
  const auto edges_of = [&](std::size_t ri) -> const RelationStore<Scalar>& {
    return rels[ri].read ? rels[ri].read->edges : *relations[ri].edges;
  };
  for (std::size_t ri = 0; ri < relations.size(); ++ri) {
    const SchemaRelation& rt = relation_types[ri];
    check_hetero_conv_edge_attributes(*relations[ri].edges, o.relations[ri], prefix, rt.name);
    if (const auto rows = read_rows_of(rt.dst_type)) {
      rels[ri].read = in_edges_of_rows(*relations[ri].edges, *rows);
      for (Index e : rels[ri].read->edge_of) rels[ri].receiver_rows.push_back(relations[ri].edges->dst()[static_cast<std::size_t>(e)]);
    }
    const RelationStore<Scalar>& edges = edges_of(ri);
    if (edges.num_edges() == 0 || o.relations[ri].message != MessageKind::Mlp) continue;
    const ad::Var<Scalar> w = tape.param(modules[ri].message_first->weight());
    rels[ri].receiver_block = types[rt.dst_type].blocks.size();
    types[rt.dst_type].blocks.push_back({w, 0});
    rels[ri].sender_block = types[rt.src_type].blocks.size();
    types[rt.src_type].blocks.push_back({w, o.in_dims[rt.dst_type]});
    if (self[rt.src_type]) continue;
    std::vector<Index>& row = types[rt.src_type].product_row;  // marks the read rows first (0), numbered below
    row.resize(static_cast<std::size_t>(x[rt.src_type].rows()), -1);
    for (Index j : edges.src()) row[static_cast<std::size_t>(j)] = 0;
  }
  for (std::size_t t = 0; t < types.size(); ++t) {
    TypePass& p = types[t];
    if (p.blocks.empty()) continue;
    const std::span<const ad::WeightBlock<Scalar>> type_blocks(p.blocks);
    std::vector<Index> read_rows;
    for (std::size_t j = 0; j < p.product_row.size(); ++j)
      if (p.product_row[j] == 0) {
        p.product_row[j] = static_cast<Index>(read_rows.size());
        read_rows.push_back(static_cast<Index>(j));
      }
    if (static_cast<Index>(read_rows.size()) == x[t].rows()) p.product_row.clear();  // every row is read
    p.product = ad::linear_blocks(p.product_row.empty() ? x[t] : ad::gather_rows(x[t], read_rows), type_blocks);
    p.columns = ad::linear_blocks_offsets(type_blocks);
    if (!self[t]) continue;
    const ad::Var<Scalar> self_hidden = ad::slice_cols(p.product, 0, o.hidden);
    const auto rows = read_rows_of(t);
    p.terms.push_back(self[t]->layer(1).forward(tape, rows ? ad::gather_rows(self_hidden, *rows) : self_hidden));
  }
  for (std::size_t ri = 0; ri < relations.size(); ++ri) {
    const SchemaRelation& rt = relation_types[ri];
    const HeteroConvRelationInput<Scalar>& r = relations[ri];
    const RelationOptions& ro = o.relations[ri];
    const RelationStore<Scalar>& edges = edges_of(ri);
    if (edges.num_edges() == 0) continue;  // every destination is isolated: the term is exactly 0
    const TypePass& src = types[rt.src_type];
    TypePass& dst = types[rt.dst_type];
    RowMatrix<Scalar> geometry;
    MessageNodeTerms<Scalar> node_terms;
    if (ro.message == MessageKind::Mlp) {
      geometry = edge_geometry(*r.edges, *r.src_nodes, *r.dst_nodes, o.relative_frame, o.position_scale, rt.name,
                               type_names[rt.dst_type]);
      if (rels[ri].read) geometry = geometry(rels[ri].read->edge_of, Eigen::all).eval();
      std::vector<Index>& sender_rows = rels[ri].sender_rows;
      if (!src.product_row.empty())
        for (Index j : edges.src()) sender_rows.push_back(src.product_row[static_cast<std::size_t>(j)]);
      node_terms = {dst.product, dst.columns[rels[ri].receiver_block],
                    rels[ri].read ? std::span<const Index>(rels[ri].receiver_rows) : edges.dst(),
                    src.product, src.columns[rels[ri].sender_block],
                    sender_rows.empty() ? edges.src() : sender_rows};
    }
    // f_r runs on the destinations with an in-edge only; its rows are placed into zeros for the others, which
    // is what mask_r gives them. Ascending destinations keep the edges' order, so in_edges_of_rows renumbers
    // only their destinations: the aggregation's segments.
    std::vector<Index> touched;
    for (Index d = 0; d < edges.num_dst(); ++d)
      if (edges.in_degree(d) > 0) touched.push_back(d);
    const ad::Var<Scalar> x_src = x[rt.src_type];
    if (static_cast<Index>(touched.size()) == edges.num_dst()) {
      dst.terms.push_back(hetero_conv_relation_term(tape, edges, edges, ro, modules[ri], x_src, node_terms, geometry));
      continue;
    }
    const ReadEdges<Scalar> touched_edges = in_edges_of_rows(edges, touched);
    const ad::Var<Scalar> term =
        hetero_conv_relation_term(tape, edges, touched_edges.edges, ro, modules[ri], x_src, node_terms, geometry);
    dst.terms.push_back(ad::scatter_add_rows(term, touched, edges.num_dst()));
  }
  std::vector<ad::Var<Scalar>> out(types.size());
  for (std::size_t t = 0; t < types.size(); ++t) {
    const TypePass& p = types[t];
    if (p.terms.empty())
      out[t] = x[t];
    else if (p.terms.size() == 1)
      out[t] = p.terms[0];
    else
      out[t] = ad::add_n(std::span<const ad::Var<Scalar>>(p.terms));
  }
  return out;
}

}  // namespace detail

template <class Schema, class Scalar = float>
class HeteroConv : public nn::Module<Scalar> {
public:
  using Features = NodeFeatures<Schema, Scalar>;

  /// Throws dyngraph::Error on inconsistent options: list sizes that differ from the schema, out_dim <= 0,
  /// position_scale not finite and > 0, edge attributes on a SourceLinear relation, a relation into a node
  /// type that is not updated.
  HeteroConv(ad::ParameterStore<Scalar>& store, std::string prefix, HeteroConvOptions options, nn::Rng& rng)
      : nn::Module<Scalar>(store, std::move(prefix)),
        o_(std::move(options)),
        type_names_(Schema::type_names()),
        relation_types_(Schema::relation_types()) {
    detail::build_hetero_conv<Scalar>(store, this->prefix(), o_, type_names_, relation_types_, rng, self_, rel_);
  }

  /// Per node type, schema order: the rows of its output the caller reads (std::nullopt: every row).
  using ReadRows = std::array<std::optional<std::span<const Index>>, Schema::num_node_types>;

  /// One layer on graph `g` with input features `x` (x.get<T>() is N_T x in_T) -> N_T x out_dim per updated
  /// type (the input Var for the others). Coordinates, headings and edges are read from `g` during the call;
  /// the tape keeps copies of what backward needs.
  /// Throws dyngraph::Error if a feature width or a relation's edge attribute width differs from the options
  /// (the attribute width is checked whenever the relation has edges or attribute columns), or if the
  /// receiver frame is asked for and a destination type lacks a valid `heading` attribute.
  Features forward(ad::Tape<Scalar>& tape, const HeteroGraph<Schema, Scalar>& g, const Features& x) const {
    return forward(tape, g, x, ReadRows{});
  }

  /// The same, computing only the rows `read` lists (see the file comment, Read rows): a type given rows gets
  /// rows.size() x out_dim, row k being the full output's row rows[k]. Throws dyngraph::Error as above, and if
  /// read rows are given for a type that is not updated, or a row is out of range or listed twice.
  Features forward(ad::Tape<Scalar>& tape, const HeteroGraph<Schema, Scalar>& g, const Features& x,
                   const ReadRows& read) const {
    std::array<detail::HeteroConvRelationInput<Scalar>, Schema::num_relations> relations;
    for (std::size_t r = 0; r < Schema::num_relations; ++r)
      relations[r] = {&g.edges_at(r), &g.nodes_at(relation_types_[r].src_type),
                      &g.nodes_at(relation_types_[r].dst_type)};
    std::array<ad::Var<Scalar>, Schema::num_node_types> inputs;
    for (std::size_t t = 0; t < Schema::num_node_types; ++t) inputs[t] = x.at(t);
    const std::vector<ad::Var<Scalar>> z = detail::hetero_conv_forward<Scalar>(
        tape, this->prefix(), o_, self_, rel_, relation_types_, relations, inputs, read, type_names_);
    Features out;
    for (std::size_t t = 0; t < Schema::num_node_types; ++t) out.at(t) = z[t];
    return out;
  }

  const HeteroConvOptions& options() const noexcept { return o_; }

private:
  HeteroConvOptions o_;
  std::array<std::string_view, Schema::num_node_types> type_names_;
  std::array<SchemaRelation, Schema::num_relations> relation_types_;
  std::vector<std::optional<nn::MLP<Scalar>>> self_;  // per node type; empty for types not updated
  std::vector<detail::HeteroConvRelation<Scalar>> rel_;  // per relation, schema order
};

template <class Scalar>
void detail::build_hetero_conv(ad::ParameterStore<Scalar>& store, const std::string& prefix, HeteroConvOptions& o,
                               std::span<const std::string_view> type_names,
                               std::span<const SchemaRelation> relation_types, nn::Rng& rng,
                               std::vector<std::optional<nn::MLP<Scalar>>>& self,
                               std::vector<HeteroConvRelation<Scalar>>& modules) {
  const std::size_t num_types = type_names.size(), num_relations = relation_types.size();
  if (o.in_dims.size() != num_types)
    dyngraph::detail::throw_message<Error>({"HeteroConv '", prefix, "': in_dims has ", o.in_dims.size(),
                                            " entries, the schema has ", num_types, " node types"});
  if (o.out_dim <= 0) dyngraph::detail::throw_message<Error>({"HeteroConv '", prefix, "': out_dim must be > 0"});
  check_position_scale(o.position_scale, "HeteroConv '" + prefix + "'");
  if (o.message_dim == 0) o.message_dim = o.out_dim;
  if (o.hidden == 0) o.hidden = o.out_dim;
  if (o.relations.empty()) o.relations.assign(num_relations, o.relation);
  if (o.relations.size() != num_relations)
    dyngraph::detail::throw_message<Error>({"HeteroConv '", prefix, "': relations has ", o.relations.size(),
                                            " entries, the schema has ", num_relations, " relations"});
  if (o.updated_types.empty()) o.updated_types.assign(num_types, true);
  if (o.updated_types.size() != num_types)
    dyngraph::detail::throw_message<Error>({"HeteroConv '", prefix, "': updated_types has ", o.updated_types.size(),
                                            " entries, the schema has ", num_types, " node types"});
  self.resize(num_types);
  for (std::size_t t = 0; t < num_types; ++t)
    if (o.updated_types[t])
      self[t].emplace(store, ad::join_name(prefix, "self." + std::string(type_names[t])),
                      hetero_conv_mlp_options(o, o.in_dims[t], o.out_dim), rng);
  for (std::size_t r = 0; r < num_relations; ++r) {
    const SchemaRelation& rt = relation_types[r];
    modules.push_back(make_hetero_conv_relation<Scalar>(store, prefix, rt.name, o.relations[r], o,
                                                        std::string(type_names[rt.dst_type]),
                                                        o.updated_types[rt.dst_type], o.in_dims[rt.dst_type],
                                                        o.in_dims[rt.src_type], rng));
  }
}

template <class Scalar>
detail::HeteroConvRelation<Scalar> detail::make_hetero_conv_relation(
    ad::ParameterStore<Scalar>& store, const std::string& prefix, const std::string& relation,
    const RelationOptions& ro, const HeteroConvOptions& o, const std::string& dst_type, bool dst_updated,
    Index in_dst, Index in_src, nn::Rng& rng) {
  if (!dst_updated)
    dyngraph::detail::throw_message<Error>({"HeteroConv '", prefix, "': relation ", relation, " goes into node type ",
                                            dst_type, ", which updated_types excludes"});
  if (ro.message == MessageKind::SourceLinear && ro.edge_attr_dim != 0)
    dyngraph::detail::throw_message<Error>(
        {"HeteroConv '", prefix, "': relation ", relation,
         " has SourceLinear messages, which take no edge attributes (edge_attr_dim = ", ro.edge_attr_dim, ")"});
  const std::string name = parameter_safe_name(relation);
  // The Mlp message is nn::MLP's layers under nn::MLP's names, built here layer by layer so that the forward pass
  // can split the first weight by columns.
  const std::string message = ad::join_name(prefix, "message." + name);
  HeteroConvRelation<Scalar> m;
  if (ro.message == MessageKind::Mlp) {
    m.message_first.emplace(store, ad::join_name(message, "layers.0"), in_dst + in_src + 3 + ro.edge_attr_dim,
                            o.hidden, rng);
    m.message_second.emplace(store, ad::join_name(message, "layers.1"), o.hidden, o.message_dim, rng);
  } else {
    m.message_first.emplace(store, message, in_src, o.message_dim, rng);
  }
  if (ro.aggregation == Aggregation::Softmax)
    m.attention.emplace(store, ad::join_name(prefix, "attention." + name), o.message_dim, 1, rng, false);
  m.update.emplace(store, ad::join_name(prefix, "update." + name), hetero_conv_mlp_options(o, o.message_dim, o.out_dim),
                   rng);
  return m;
}

template <class Scalar>
void detail::check_hetero_conv_edge_attributes(const RelationStore<Scalar>& edges, const RelationOptions& ro,
                                               const std::string& prefix, const std::string& relation) {
  const Index found = edges.edge_attr().cols();
  if ((edges.num_edges() == 0 && found == 0) || found == ro.edge_attr_dim) return;
  dyngraph::detail::throw_message<Error>({"HeteroConv '", prefix, "': relation ", relation, " has ", found,
                                          " edge attribute columns, expected ", ro.edge_attr_dim,
                                          " (RelationOptions::edge_attr_dim); build it with to_relation_store(list, "
                                          "DistanceAttribute::none) if the columns are not message inputs"});
}

template <class Scalar>
ad::Var<Scalar> detail::hetero_conv_relation_term(ad::Tape<Scalar>& tape, const RelationStore<Scalar>& edges,
                                                  const RelationStore<Scalar>& segments, const RelationOptions& ro,
                                                  const HeteroConvRelation<Scalar>& m, ad::Var<Scalar> x_src,
                                                  const MessageNodeTerms<Scalar>& node_terms,
                                                  const RowMatrix<Scalar>& geometry) {
  const Index nd = segments.num_dst();
  const std::span<const Index> segment = segments.dst();
  // AGG_r: num_dst x message_dim.
  const ad::Var<Scalar> agg = [&] {
    if (ro.message == MessageKind::SourceLinear && ro.aggregation != Aggregation::Softmax)
      return aggregate_neighbors(m.message_first->forward(tape, x_src), segments, ro.aggregation);
    ad::Var<Scalar> msg;  // m_r(e): E x message_dim
    if (ro.message == MessageKind::SourceLinear) {
      msg = ad::gather_rows(m.message_first->forward(tape, x_src), edges.src());
    } else {
      const nn::Linear<Scalar>& first = *m.message_first;
      const Index edge_cols = 3 + ro.edge_attr_dim;
      RowMatrix<Scalar> edge_inputs(edges.num_edges(), edge_cols);  // [geometry, edge attributes]
      edge_inputs.leftCols(3) = geometry;
      edge_inputs.rightCols(edge_cols - 3) = edges.edge_attr();
      const ad::Var<Scalar> w = tape.param(first.weight());
      const ad::Var<Scalar> per_edge = ad::linear(tape.constant(std::move(edge_inputs)),
                                                  ad::slice_cols(w, w.cols() - edge_cols, edge_cols), tape.param(*first.bias()));
      const ad::Var<Scalar> hidden =
          ad::relu_gather_add_blocks(node_terms.receiver, node_terms.receiver_col, node_terms.receiver_rows, node_terms.sender,
                                     node_terms.sender_col, node_terms.sender_rows, per_edge);
      msg = m.message_second->forward(tape, hidden);
    }
    switch (ro.aggregation) {
      case Aggregation::Sum:
        return ad::scatter_add_rows(msg, segment, nd);
      case Aggregation::Mean:
        return ad::scatter_mean_rows(msg, segment, nd);
      case Aggregation::Max:
        return ad::scatter_max_rows(msg, segment, nd);
      case Aggregation::Softmax:
        break;
    }
    const ad::Var<Scalar> alpha = ad::segment_softmax(m.attention->forward(tape, msg), segment, nd);
    return ad::scatter_add_rows(ad::mul(msg, alpha), segment, nd);
  }();
  return m.update->forward(tape, agg);
}


// The float and double instantiations of the schema-independent parts: extern with DYNGRAPH_COMPILED, defined
// once in the dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_MP_HETERO_CONV(PREFIX, Scalar)                                                      \
  PREFIX template struct ReadEdges<Scalar>;                                                                        \
  PREFIX template ReadEdges<Scalar> in_edges_of_rows<Scalar>(const RelationStore<Scalar>&, std::span<const Index>); \
  PREFIX template detail::HeteroConvRelation<Scalar> detail::make_hetero_conv_relation<Scalar>(                    \
      ad::ParameterStore<Scalar>&, const std::string&, const std::string&, const RelationOptions&,                 \
      const HeteroConvOptions&, const std::string&, bool, Index, Index, nn::Rng&);                                 \
  PREFIX template void detail::check_hetero_conv_edge_attributes<Scalar>(                                          \
      const RelationStore<Scalar>&, const RelationOptions&, const std::string&, const std::string&);               \
  PREFIX template ad::Var<Scalar> detail::hetero_conv_relation_term<Scalar>(                                       \
      ad::Tape<Scalar>&, const RelationStore<Scalar>&, const RelationStore<Scalar>&, const RelationOptions&,       \
      const detail::HeteroConvRelation<Scalar>&, ad::Var<Scalar>, const detail::MessageNodeTerms<Scalar>&,         \
      const RowMatrix<Scalar>&);                                                                              \
  PREFIX template void detail::build_hetero_conv<Scalar>(                                                        \
      ad::ParameterStore<Scalar>&, const std::string&, HeteroConvOptions&, std::span<const std::string_view>,     \
      std::span<const SchemaRelation>, nn::Rng&, std::vector<std::optional<nn::MLP<Scalar>>>&,                      \
      std::vector<detail::HeteroConvRelation<Scalar>>&);                                                          \
  PREFIX template std::vector<ad::Var<Scalar>> detail::hetero_conv_forward<Scalar>(                               \
      ad::Tape<Scalar>&, const std::string&, const HeteroConvOptions&,                                           \
      std::span<const std::optional<nn::MLP<Scalar>>>, std::span<const detail::HeteroConvRelation<Scalar>>,       \
      std::span<const SchemaRelation>, std::span<const detail::HeteroConvRelationInput<Scalar>>,                    \
      std::span<const ad::Var<Scalar>>, std::span<const std::optional<std::span<const Index>>>,                     \
      std::span<const std::string_view>);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_MP_HETERO_CONV)

}  // namespace dyngraph::mp
