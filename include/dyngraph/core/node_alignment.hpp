#pragma once
/// \file
/// Matching the nodes of one type between two graphs by their stable ids, for recurrent state when agents come
/// and go between snapshots.

#include <algorithm>
#include <vector>

#include "dyngraph/core/node_store.hpp"

namespace dyngraph {

/// How the nodes of a later store (`to`) relate to an earlier one (`from`).
struct NodeAlignment {
  /// For each row of `to`: the row of the same id in `from`, or -1 if the node entered.
  std::vector<Index> from_row;
  /// Ids present in `to` but not in `from`, in `to` row order.
  std::vector<NodeId> entered;
  /// Ids present in `from` but not in `to`, in `from` row order.
  std::vector<NodeId> left;

  /// Carries per-node rows (e.g. a recurrent hidden state, one row per node of `from`) over to the rows of `to`:
  /// row i of the result is state.row(from_row[i]), or `fill` for nodes that entered. Assigns a new matrix.
  template <class Derived>
  auto carry(const Eigen::MatrixBase<Derived>& state, typename Derived::Scalar fill = 0) const {
    using S = typename Derived::Scalar;
    RowMatrix<S> out(static_cast<Index>(from_row.size()), state.cols());
    for (std::size_t i = 0; i < from_row.size(); ++i) {
      if (from_row[i] >= 0)
        out.row(static_cast<Index>(i)) = state.row(from_row[i]);
      else
        out.row(static_cast<Index>(i)).setConstant(fill);
    }
    return out;
  }
};

/// Aligns `to` against `from` by id. O(|from| + |to|).
template <class Scalar>
NodeAlignment align_nodes(const NodeStore<Scalar>& from, const NodeStore<Scalar>& to) {
  NodeAlignment a;
  a.from_row.resize(static_cast<std::size_t>(to.size()));
  for (Index i = 0; i < to.size(); ++i) {
    const NodeId id = to.ids()[static_cast<std::size_t>(i)];
    const auto r = from.index_of(id);
    a.from_row[static_cast<std::size_t>(i)] = r ? *r : -1;
    if (!r) a.entered.push_back(id);
  }
  for (NodeId id : from.ids())
    if (!to.index_of(id)) a.left.push_back(id);
  return a;
}

}  // namespace dyngraph
