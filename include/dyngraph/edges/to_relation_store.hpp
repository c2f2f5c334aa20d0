#pragma once
/// \file
/// EdgeList -> RelationStore, optionally with the per-edge distance (metres) as the edge attribute.

#include <string>
#include <vector>

#include "dyngraph/core/relation_store.hpp"
#include "dyngraph/edges/edge_list.hpp"
#include "dyngraph/util/error_message.hpp"

namespace dyngraph {

/// Whether to_relation_store keeps the builder's distances.
enum class DistanceAttribute { none, metres };

/// A RelationStore with the edges of `list` (num_src x num_dst nodes, the same (dst, src) order, edge_ids
/// 0..E-1 in list order). By default (DistanceAttribute::none) the edge attributes are E x 0, which is what
/// HeteroConv and the graph Transformer expect unless told an edge width; with DistanceAttribute::metres they
/// are E x 1, the distance in metres under list.metric (converted to Scalar). O(E + num_dst). Throws GraphError (from
/// RelationStore::validate or here) if the list was altered
/// into an invalid or unsorted one.
template <class Scalar = float>
RelationStore<Scalar> to_relation_store(const EdgeList& list, DistanceAttribute attribute = DistanceAttribute::none) {
  const Index e = list.num_edges();
  std::vector<Index> offsets(static_cast<std::size_t>(list.num_dst) + 1, 0);
  if (list.src.size() != list.dst.size() || list.distance.size() != list.dst.size())
    throw GraphError("to_relation_store: src, dst and distance have different lengths");
  Index previous = 0;
  for (const Index d : list.dst) {
    if (d < previous || d >= list.num_dst)
      detail::throw_message<GraphError>({"to_relation_store: destination ", d, " is out of range for ", list.num_dst,
                                         " nodes or out of (dst, src) order"});
    ++offsets[static_cast<std::size_t>(d) + 1];
    previous = d;
  }
  for (std::size_t i = 1; i < offsets.size(); ++i) offsets[i] += offsets[i - 1];
  RowMatrix<Scalar> attr(e, attribute == DistanceAttribute::metres ? 1 : 0);
  if (attribute == DistanceAttribute::metres) {
    for (Index k = 0; k < e; ++k) attr(k, 0) = static_cast<Scalar>(list.distance[static_cast<std::size_t>(k)]);
  }
  RelationStore<Scalar> store =
      RelationStore<Scalar>::from_csc(list.num_src, list.num_dst, std::move(offsets), list.src, {}, std::move(attr));
  store.validate("to_relation_store");
  return store;
}

}  // namespace dyngraph
