#pragma once
/// \file
/// `progd::FusionGcn` (paper Sec. 3.2 and Eq. enc, H_l = HeteroGCN(H_{l-1}, A)): layers of the heterogeneous
/// operator over the static graph at t = 0 (FusionSchema: agent->agent within a radius, lane->agent from the DFS
/// candidates, agent->lane, the four road relations), for both node types, each followed by a residual and a
/// LayerNorm: H_l = LN(H_{l-1} + HeteroConv_l(H_{l-1})). Output: h_i for every agent (and the fused lanes).
///
/// Shapes: agents N x d, lanes L x d -> the same. Parameters: `layers.<l>.*` (HeteroConv names),
/// `norms.<l>.agent.*`, `norms.<l>.lane.*`.
///
/// Read rows (FusionReadRows): a caller that reads only some rows of the output names them per node type; the
/// last layer then runs for that type only what those rows need (HeteroConv's read rows: g_T's second layer,
/// the in-edges' messages, AGG and f_r on the rows), and its residual and LayerNorm on those rows. The output
/// of such a type is COMPACT: rows.size() x d, row k holding the fused features of node rows[k], the same
/// values as the full forward's row rows[k] in exact arithmetic. Earlier layers run on every row (the last
/// layer's messages read them).

#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "dyngraph/mp.hpp"
#include "progd/config.hpp"
#include "progd/explicit_instantiation.hpp"
#include "progd/schema.hpp"

namespace progd {

/// The HeteroConv options every ProgD heterogeneous layer shares: max aggregation, MLP messages on
/// [x_i, x_j, geometry] (paper Eq. hgcn), width d, the configured edge geometry.
inline dyngraph::mp::HeteroConvOptions hetero_layer_options(const Config& c, std::vector<Index> in_dims) {
  dyngraph::mp::HeteroConvOptions o;
  o.in_dims = std::move(in_dims);
  o.out_dim = c.hidden;
  o.relation.aggregation = dyngraph::mp::Aggregation::Max;
  o.relation.message = dyngraph::mp::MessageKind::Mlp;
  o.relative_frame = c.geometry.receiver_frame ? dyngraph::mp::RelativeFrame::receiver : dyngraph::mp::RelativeFrame::map;
  o.position_scale = c.geometry.position_scale_m;
  return o;
}

/// The output rows a FusionGcn caller reads, per node type (std::nullopt: every row, in node order); see the
/// file comment. The spans must stay valid during forward.
struct FusionReadRows {
  std::optional<std::span<const Index>> agents;
  std::optional<std::span<const Index>> lanes;
};

template <class Scalar = float>
class FusionGcn : public nn::Module<Scalar> {
public:
  using Features = dyngraph::mp::NodeFeatures<FusionSchema, Scalar>;

  FusionGcn(ad::ParameterStore<Scalar>& store, std::string prefix, const Config& c, nn::Rng& rng);

  /// agents N x d, lanes L x d on `graph` -> fused features of both types: N x d and L x d, or for a type
  /// given rows in `read`, rows.size() x d in the order of the rows (see the file comment). Throws
  /// dyngraph::Error as HeteroConv::forward, and if a read row is out of range or listed twice.
  Features forward(ad::Tape<Scalar>& tape, const FusionGraph<Scalar>& graph, Features x,
                   const FusionReadRows& read = {}) const;

private:
  std::vector<dyngraph::mp::HeteroConv<FusionSchema, Scalar>> layers_;
  std::vector<nn::LayerNorm<Scalar>> agent_norms_, lane_norms_;
};

// The bodies are outside the class, so they are not inline: with dyngraph::progd_compiled (extern
// instantiation, below) a translation unit that uses the block does not compile them again.
template <class Scalar>
FusionGcn<Scalar>::FusionGcn(ad::ParameterStore<Scalar>& store, std::string prefix, const Config& c, nn::Rng& rng)
    : nn::Module<Scalar>(store, std::move(prefix)) {
  for (Index l = 0; l < c.fusion.layers; ++l) {
    const std::string id = std::to_string(l);
    layers_.emplace_back(store, this->child_name("layers." + id), hetero_layer_options(c, {c.hidden, c.hidden}), rng);
    agent_norms_.emplace_back(store, this->child_name("norms." + id + ".agent"), c.hidden);
    lane_norms_.emplace_back(store, this->child_name("norms." + id + ".lane"), c.hidden);
  }
}

template <class Scalar>
typename FusionGcn<Scalar>::Features FusionGcn<Scalar>::forward(ad::Tape<Scalar>& tape,
                                                                const FusionGraph<Scalar>& graph, Features x,
                                                                const FusionReadRows& read) const {
  // The residual's input: x itself, or its read rows (the last layer's output is compact on them).
  const auto rows_of = [](ad::Var<Scalar> v, const std::optional<std::span<const Index>>& rows) {
    return rows ? ad::gather_rows(v, *rows) : v;
  };
  for (std::size_t l = 0; l < layers_.size(); ++l) {
    const bool last = l + 1 == layers_.size();
    typename dyngraph::mp::HeteroConv<FusionSchema, Scalar>::ReadRows layer_read{};
    if (last) {
      layer_read[FusionSchema::template node_index<AgentNode>()] = read.agents;
      layer_read[FusionSchema::template node_index<LaneNode>()] = read.lanes;
    }
    const Features z = layers_[l].forward(tape, graph, x, layer_read);
    const ad::Var<Scalar> agents = last ? rows_of(x.template get<AgentNode>(), read.agents) : x.template get<AgentNode>();
    const ad::Var<Scalar> lanes = last ? rows_of(x.template get<LaneNode>(), read.lanes) : x.template get<LaneNode>();
    x.template get<AgentNode>() = agent_norms_[l].forward(tape, ad::add(agents, z.template get<AgentNode>()));
    x.template get<LaneNode>() = lane_norms_[l].forward(tape, ad::add(lanes, z.template get<LaneNode>()));
  }
  return x;
}

// The float instantiations of this header: extern with PROGD_COMPILED, defined once in the
// dyngraph::progd_compiled library (see progd/explicit_instantiation.hpp).
#define PROGD_INSTANTIATIONS_FUSION_GCN(PREFIX, Scalar) \
  PREFIX template class FusionGcn<Scalar>;
PROGD_EXTERN_FLOAT(PROGD_INSTANTIATIONS_FUSION_GCN)

}  // namespace progd
