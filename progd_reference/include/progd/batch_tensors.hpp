#pragma once
/// \file
/// `progd::batch_tensors`: everything of a SceneBatch that the network reads, as named tensors (a safetensors
/// file via dyngraph::io::save_safetensors), so that another implementation of ProgD (the PyTorch twin,
/// bench/peer/progd_torch.py) consumes exactly the inputs the C++ model sees. Written by `progd export-inputs`.
///
/// Names and shapes (N agents, L lane nodes, Q polylines, n targets, B scenarios; rows as in SceneBatch):
///   agents.history          (N T_o) x 13 f32   per observed step features (forecast::make_scene_inputs)
///   agents.history_padding  N x T_o i64        1 = step missing
///   agents.position         N x 2 f64          present position, scene frame, metres
///   agents.heading          N x 2 f32          (cos, sin) of the present heading (the graphs' heading attribute)
///   agents.offsets, lanes.offsets, polylines.offsets, targets.offsets   (B + 1) i64
///   lanes.features          L x 11 f32; lanes.position L x 2 f64; lanes.heading L x 2 f32 (lane direction)
///   lanes.polyline_of       L i64              polyline row of each lane node (pooling groups)
///   polylines.position      Q x 2 f64 (mean of the nodes); polylines.heading Q x 2 f32
///   lanes.edges.<t>, polylines.edges.<t>   E x 2 i64 (src, dst), t in predecessor, successor, left, right
///   fusion.agent_agent      E x 2 i64          the static agent->agent edges at t = 0 (fusion radius)
///   candidates.offsets      (N + 1) i64, candidates.lanes i64: DFS candidate lane rows of agent a are
///                           lanes[offsets[a] .. offsets[a+1])
///   targets.rows            n i64              agent row of each target
///   targets.future          n x 2 T_f f32, targets.future_valid n x T_f i64 (only with ground truth)
/// Metadata: "config" (progd::to_json of the model's config), "format" = "progd-batch-1".
/// Edge lists are in the CSC order of the batch's relation stores.

#include <cstdint>
#include <string>
#include <vector>

#include "dyngraph/io/safetensors.hpp"
#include "progd/explicit_instantiation.hpp"
#include "progd/scene_batch.hpp"

namespace progd {

namespace detail {

inline dyngraph::io::Tensor index_tensor(std::span<const Index> values) {
  std::vector<std::int64_t> v(values.begin(), values.end());
  return dyngraph::io::Tensor::from_values<std::int64_t>({static_cast<std::int64_t>(v.size())}, v);
}

inline dyngraph::io::Tensor mask_tensor(const dyngraph::ad::Mask& m) {
  std::vector<std::int64_t> v;
  v.reserve(static_cast<std::size_t>(m.size()));
  for (Index i = 0; i < m.rows(); ++i)
    for (Index j = 0; j < m.cols(); ++j) v.push_back(m(i, j) ? 1 : 0);
  return dyngraph::io::Tensor::from_values<std::int64_t>({m.rows(), m.cols()}, v);
}

template <class Scalar>
dyngraph::io::Tensor edge_tensor(const dyngraph::RelationStore<Scalar>& r) {
  std::vector<std::int64_t> v;
  v.reserve(static_cast<std::size_t>(2 * r.num_edges()));
  for (Index e = 0; e < r.num_edges(); ++e) {
    v.push_back(r.src()[static_cast<std::size_t>(e)]);
    v.push_back(r.dst()[static_cast<std::size_t>(e)]);
  }
  return dyngraph::io::Tensor::from_values<std::int64_t>({r.num_edges(), 2}, v);
}

// position, heading of one node store under `prefix`.
template <class Scalar>
void add_node_geometry(dyngraph::io::TensorFile& f, const std::string& prefix, const dyngraph::NodeStore<Scalar>& s) {
  f.tensors[prefix + ".position"] = dyngraph::io::Tensor::from_matrix<double>(dyngraph::RowMatrix<double>(s.coordinates()));
  f.tensors[prefix + ".heading"] = dyngraph::io::Tensor::from_matrix<Scalar>(s.attribute(kHeadingAttribute));
}

}  // namespace detail

/// The tensors of `b` for a model with `config` (see the file comment).
template <class Scalar = float>
dyngraph::io::TensorFile batch_tensors(const SceneBatch<Scalar>& b, const Config& config) {
  using dyngraph::io::Tensor;
  dyngraph::io::TensorFile f;
  f.metadata["format"] = "progd-batch-1";
  f.metadata["config"] = to_json(config).dump();
  f.tensors["agents.history"] = Tensor::from_matrix<Scalar>(b.history);
  f.tensors["agents.history_padding"] = detail::mask_tensor(b.history_padding);
  detail::add_node_geometry(f, "agents", b.fusion_graph.template nodes<AgentNode>());
  detail::add_node_geometry(f, "lanes", b.lane_graph.template nodes<LaneNode>());
  detail::add_node_geometry(f, "polylines", b.polyline_graph.template nodes<PolylineNode>());
  f.tensors["lanes.features"] = Tensor::from_matrix<Scalar>(b.lane_graph.template nodes<LaneNode>().features());
  f.tensors["lanes.polyline_of"] = detail::index_tensor(b.polyline_of);
  f.tensors["agents.offsets"] = detail::index_tensor(b.agent_offsets);
  f.tensors["lanes.offsets"] = detail::index_tensor(b.lane_offsets);
  f.tensors["polylines.offsets"] = detail::index_tensor(b.polyline_offsets);
  f.tensors["targets.offsets"] = detail::index_tensor(b.target_offsets);
  f.tensors["targets.rows"] = detail::index_tensor(b.targets);
  f.tensors["lanes.edges.predecessor"] = detail::edge_tensor(b.lane_graph.template edges<LanePredecessor>());
  f.tensors["lanes.edges.successor"] = detail::edge_tensor(b.lane_graph.template edges<LaneSuccessor>());
  f.tensors["lanes.edges.left"] = detail::edge_tensor(b.lane_graph.template edges<LaneLeft>());
  f.tensors["lanes.edges.right"] = detail::edge_tensor(b.lane_graph.template edges<LaneRight>());
  f.tensors["polylines.edges.predecessor"] = detail::edge_tensor(b.polyline_graph.template edges<PolylinePredecessor>());
  f.tensors["polylines.edges.successor"] = detail::edge_tensor(b.polyline_graph.template edges<PolylineSuccessor>());
  f.tensors["polylines.edges.left"] = detail::edge_tensor(b.polyline_graph.template edges<PolylineLeft>());
  f.tensors["polylines.edges.right"] = detail::edge_tensor(b.polyline_graph.template edges<PolylineRight>());
  f.tensors["fusion.agent_agent"] = detail::edge_tensor(b.fusion_graph.template edges<AgentToAgent>());
  std::vector<Index> offsets{0}, lanes;
  for (Index a = 0; a < b.num_agents(); ++a) {
    for (Index l : b.candidates.list(a)) lanes.push_back(l);
    offsets.push_back(static_cast<Index>(lanes.size()));
  }
  f.tensors["candidates.offsets"] = detail::index_tensor(offsets);
  f.tensors["candidates.lanes"] = detail::index_tensor(lanes);
  if (b.has_future()) {
    f.tensors["targets.future"] = Tensor::from_matrix<Scalar>(b.future);
    f.tensors["targets.future_valid"] = detail::mask_tensor(b.future_valid);
  }
  return f;
}

// The float instantiations of this header: extern with PROGD_COMPILED, defined once in the
// dyngraph::progd_compiled library (see progd/explicit_instantiation.hpp).
#define PROGD_INSTANTIATIONS_BATCH_TENSORS(PREFIX, Scalar) \
  PREFIX template dyngraph::io::TensorFile batch_tensors<Scalar>(const SceneBatch<Scalar>&, const Config&);
PROGD_EXTERN_FLOAT(PROGD_INSTANTIATIONS_BATCH_TENSORS)

}  // namespace progd
