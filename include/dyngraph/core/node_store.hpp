#pragma once
/// \file
/// NodeStore: the nodes of one type in one graph — stable ids, 2-D coordinates, a feature matrix and optional
/// named per-node attributes, all row-aligned (row i of every matrix belongs to ids()[i]).

#include <cmath>
#include <initializer_list>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "dyngraph/util/error.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph {

/// Nodes of one type. Ids are unique within a store and stable across snapshots: an agent keeps its NodeId
/// when others appear or vanish, so rows of two snapshots are matched by id (see align_nodes), never by position.
/// Value type. Not thread-safe for concurrent mutation; const access is safe from many threads.
template <class Scalar = float>
class NodeStore {
public:
  /// An empty store (0 nodes, 0 features).
  NodeStore() = default;

  /// `ids`: N unique ids; `coords`: N x 2 metres, finite; `features`: N x F (a 0 x 0 matrix means F = 0).
  /// Throws GraphError on a size mismatch, a duplicate id or a non-finite coordinate.
  NodeStore(std::vector<NodeId> ids, Coordinates coords, RowMatrix<Scalar> features = {});

  /// N nodes with ids 0..N-1 and the given coordinates (lane nodes, particles: anything without external ids).
  static NodeStore with_coordinates(Coordinates coords, RowMatrix<Scalar> features = {}) {
    std::vector<NodeId> ids(static_cast<std::size_t>(coords.rows()));
    for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = static_cast<NodeId>(i);
    return NodeStore(std::move(ids), std::move(coords), std::move(features));
  }

  Index size() const noexcept { return static_cast<Index>(ids_.size()); }
  bool empty() const noexcept { return ids_.empty(); }

  std::span<const NodeId> ids() const noexcept { return ids_; }
  /// Row of the node with this id, or nullopt. O(1).
  std::optional<Index> index_of(NodeId id) const {
    auto it = index_.find(id);
    if (it == index_.end()) return std::nullopt;
    return it->second;
  }

  /// N x 2, metres. Mutable so models can move nodes between snapshots; keep the row count.
  const Coordinates& coordinates() const noexcept { return coords_; }
  Coordinates& coordinates() noexcept { return coords_; }

  /// N x F. Mutable in place; replace with set_features to change F.
  const RowMatrix<Scalar>& features() const noexcept { return features_; }
  RowMatrix<Scalar>& features() noexcept { return features_; }
  /// Replaces the feature matrix (N x F', any F'). Throws GraphError if the row count is not N.
  void set_features(RowMatrix<Scalar> f) {
    check_rows(f, "features");
    features_ = std::move(f);
  }

  /// Sets (assigns) the named attribute, an N x A matrix. Throws GraphError if the row count is not N.
  void set_attribute(const std::string& name, RowMatrix<Scalar> values) {
    check_rows(values, "attribute '" + name + "'");
    attributes_[name] = std::move(values);
  }
  bool has_attribute(std::string_view name) const { return attributes_.find(name) != attributes_.end(); }
  /// The named attribute. Throws GraphError naming the attribute if it is not set.
  const RowMatrix<Scalar>& attribute(std::string_view name) const {
    auto it = attributes_.find(name);
    if (it == attributes_.end()) detail::throw_message<GraphError>({"NodeStore: no attribute named '", name, "'"});
    return it->second;
  }
  /// All attributes by name, sorted.
  const std::map<std::string, RowMatrix<Scalar>, std::less<>>& attributes() const noexcept { return attributes_; }

  /// Checks that coordinates, features and attributes still have one row per id (they are mutable).
  /// `type_name` is used in the message.
  void validate(std::string_view type_name) const;

private:
  template <class M>
  void check_rows(const M& m, const std::string& what) const {
    if (m.rows() != size())
      detail::throw_message<GraphError>({"NodeStore: ", what, " has ", m.rows(), " rows, expected ", size()});
  }
  void rebuild_index();

  std::vector<NodeId> ids_;
  std::unordered_map<NodeId, Index> index_;
  Coordinates coords_ = Coordinates(0, 2);
  RowMatrix<Scalar> features_;
  std::map<std::string, RowMatrix<Scalar>, std::less<>> attributes_;
};

// Bodies of the longer members, after the class (see relation_store.hpp for why).

template <class Scalar>
NodeStore<Scalar>::NodeStore(std::vector<NodeId> ids, Coordinates coords, RowMatrix<Scalar> features)
    : ids_(std::move(ids)), coords_(std::move(coords)), features_(std::move(features)) {
  const Index n = size();
  if (coords_.rows() != n)
    detail::throw_message<GraphError>({"NodeStore: ", coords_.rows(), " coordinate rows for ", n, " ids"});
  if (features_.size() == 0) features_.resize(n, features_.cols());
  if (features_.rows() != n)
    detail::throw_message<GraphError>({"NodeStore: ", features_.rows(), " feature rows for ", n, " ids"});
  for (Index i = 0; i < n; ++i)
    if (!std::isfinite(coords_(i, 0)) || !std::isfinite(coords_(i, 1)))
      detail::throw_message<GraphError>(
          {"NodeStore: coordinates of node id ", ids_[static_cast<std::size_t>(i)], " (row ", i, ") are not finite"});
  rebuild_index();
}

template <class Scalar>
void NodeStore<Scalar>::validate(std::string_view type_name) const {
  auto fail = [&](std::initializer_list<detail::MessagePiece> what) {
    detail::throw_message<GraphError>({"node type '", type_name, "': "}, what);
  };
  if (coords_.rows() != size()) fail({coords_.rows(), " coordinate rows for ", size(), " nodes"});
  if (features_.rows() != size()) fail({features_.rows(), " feature rows for ", size(), " nodes"});
  for (const auto& [name, m] : attributes_)
    if (m.rows() != size()) fail({"attribute '", name, "' has ", m.rows(), " rows for ", size(), " nodes"});
}

template <class Scalar>
void NodeStore<Scalar>::rebuild_index() {
  index_.clear();
  index_.reserve(ids_.size());
  for (std::size_t i = 0; i < ids_.size(); ++i)
    if (!index_.emplace(ids_[i], static_cast<Index>(i)).second)
      detail::throw_message<GraphError>({"NodeStore: duplicate node id ", ids_[i]});
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_CORE_NODE_STORE(PREFIX, Scalar) \
  PREFIX template class NodeStore<Scalar>;
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_CORE_NODE_STORE)

}  // namespace dyngraph
