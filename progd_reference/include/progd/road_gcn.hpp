#pragma once
/// \file
/// `progd::RoadGcn` (paper Sec. 3.2, "road GCN"): four graph Transformer layers over the road graph at two
/// scales. Lane-node features are embedded by an MLP; 2 layers on the lane-node graph; max-pool the nodes into
/// their polylines; 1 layer on the polyline graph; unpool (copy each polyline's feature back to its nodes);
/// fuse with the node features (concat + linear); 1 more layer on the node graph. Output: lane embeddings.
///
/// Shapes: lane graph with L nodes (features L x kLaneNodeFeatureCount), polyline graph with Q nodes,
/// polyline_of L entries in [0, Q) -> L x d. A batch without lanes gives a 0 x d result.
/// Parameters: `embed.*`, `node_layers.0|1.*`, `polyline_layer.*`, `fuse.*`, `node_layers.2.*`.

#include <string>
#include <vector>

#include "dyngraph/mp.hpp"
#include "progd/config.hpp"
#include "progd/explicit_instantiation.hpp"
#include "progd/schema.hpp"

namespace progd {

template <class Scalar = float>
class RoadGcn : public nn::Module<Scalar> {
public:
  RoadGcn(ad::ParameterStore<Scalar>& store, std::string prefix, const Config& c, nn::Rng& rng);

  /// Lane embeddings L x d (see the file comment).
  ad::Var<Scalar> forward(ad::Tape<Scalar>& tape, const LaneGraph<Scalar>& lanes, const PolylineGraph<Scalar>& polylines,
                          std::span<const Index> polyline_of) const;

private:
  static dyngraph::mp::GraphTransformerOptions layer_options(const Config& c);

  Index hidden_;
  nn::MLP<Scalar> embed_;
  std::vector<dyngraph::mp::GraphTransformerLayer<LaneSchema, LaneNode, Scalar>> node_layers_;
  dyngraph::mp::GraphTransformerLayer<PolylineSchema, PolylineNode, Scalar> polyline_layer_;
  nn::Linear<Scalar> fuse_;
};

// The bodies are outside the class, so they are not inline: with dyngraph::progd_compiled (extern
// instantiation, below) a translation unit that uses the block does not compile them again.
template <class Scalar>
RoadGcn<Scalar>::RoadGcn(ad::ParameterStore<Scalar>& store, std::string prefix, const Config& c, nn::Rng& rng)
    : nn::Module<Scalar>(store, std::move(prefix)),
      hidden_(c.hidden),
      embed_(store, this->child_name("embed"),
             nn::MLPOptions{dyngraph::forecast::kLaneNodeFeatureCount, c.hidden, c.hidden, 2}, rng),
      polyline_layer_(store, this->child_name("polyline_layer"), layer_options(c), rng),
      fuse_(store, this->child_name("fuse"), 2 * c.hidden, c.hidden, rng) {
  for (int l = 0; l < 3; ++l)
    node_layers_.emplace_back(store, this->child_name("node_layers." + std::to_string(l)), layer_options(c), rng);
}

template <class Scalar>
ad::Var<Scalar> RoadGcn<Scalar>::forward(ad::Tape<Scalar>& tape, const LaneGraph<Scalar>& lanes,
                                         const PolylineGraph<Scalar>& polylines,
                                         std::span<const Index> polyline_of) const {
  const Index n = lanes.template num_nodes<LaneNode>();
  if (n == 0) return tape.constant(dyngraph::RowMatrix<Scalar>::Zero(0, hidden_));
  dyngraph::mp::NodeFeatures<LaneSchema, Scalar> x;
  x.template get<LaneNode>() = embed_.forward(tape, tape.constant_ref(lanes.template nodes<LaneNode>().features()));
  x = node_layers_[0].forward(tape, lanes, x);
  x = node_layers_[1].forward(tape, lanes, x);
  const ad::Var<Scalar> nodes = x.template get<LaneNode>();
  dyngraph::mp::NodeFeatures<PolylineSchema, Scalar> poly;
  poly.template get<PolylineNode>() = dyngraph::mp::pool_rows(
      nodes, polyline_of, polylines.template num_nodes<PolylineNode>(), dyngraph::mp::Pool::Max);
  poly = polyline_layer_.forward(tape, polylines, poly);
  const ad::Var<Scalar> unpooled = dyngraph::mp::unpool_rows(poly.template get<PolylineNode>(), polyline_of);
  x.template get<LaneNode>() = fuse_.forward(tape, ad::concat_cols(std::vector<ad::Var<Scalar>>{nodes, unpooled}));
  return node_layers_[2].forward(tape, lanes, x).template get<LaneNode>();
}

template <class Scalar>
dyngraph::mp::GraphTransformerOptions RoadGcn<Scalar>::layer_options(const Config& c) {
  dyngraph::mp::GraphTransformerOptions o;
  o.d_model = c.hidden;
  o.heads = c.road_gcn.heads;
  o.ff_dim = c.road_gcn.feedforward;
  o.self_loops = true;
  o.relative_frame =
      c.geometry.receiver_frame ? dyngraph::mp::RelativeFrame::receiver : dyngraph::mp::RelativeFrame::map;
  o.position_scale = c.geometry.position_scale_m;
  return o;
}

// The float instantiations of this header: extern with PROGD_COMPILED, defined once in the
// dyngraph::progd_compiled library (see progd/explicit_instantiation.hpp).
#define PROGD_INSTANTIATIONS_ROAD_GCN(PREFIX, Scalar) \
  PREFIX template class RoadGcn<Scalar>;
PROGD_EXTERN_FLOAT(PROGD_INSTANTIATIONS_ROAD_GCN)

}  // namespace progd
