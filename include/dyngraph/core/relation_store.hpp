#pragma once
/// \file
/// RelationStore: the edges of one relation in one graph, grouped by destination (CSC), with optional edge
/// attributes, plus a COO view and a source-major (CSR) mirror on demand.

#include <algorithm>
#include <initializer_list>
#include <numeric>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "dyngraph/util/error.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph {

/// Source-major copy of a RelationStore: out-edges of source s are [offsets[s], offsets[s+1]) with their
/// destinations in `dst` (ascending) and their position in the CSC arrays in `csc_edge`.
struct CsrMirror {
  std::vector<Index> offsets;   ///< num_src + 1
  std::vector<Index> dst;       ///< per edge, source-major
  std::vector<Index> csc_edge;  ///< per edge: index into the CSC arrays (src(), edge_attr() rows, ...)
};

/// Edges from `num_src` source nodes to `num_dst` destination nodes, sorted by (destination, source), ties in
/// input order. Parallel (duplicate) edges are kept. Aggregation is destination-major, so the in-edges of
/// destination d are the contiguous range [offsets()[d], offsets()[d+1]).
/// Value type; immutable after construction except for edge_attr() values. Const access is thread-safe.
template <class Scalar = float>
class RelationStore {
public:
  /// No nodes, no edges.
  RelationStore() = default;

  /// Builds from an unsorted edge list: edge e goes from src[e] to dst[e]. `edge_attr` is E x A (a 0 x 0 matrix
  /// means A = 0); its rows are reordered with the edges. Throws GraphError naming the first offending edge if an
  /// index is out of range or the lengths differ.
  static RelationStore from_edges(Index num_src, Index num_dst, std::span<const Index> src,
                                  std::span<const Index> dst, RowMatrix<Scalar> edge_attr = {});

  /// Adopts CSC arrays as they are (no sorting, no checks): call validate() before use. `edge_ids` empty means
  /// 0..E-1. For readers of stored graphs and for tests of validate().
  static RelationStore from_csc(Index num_src, Index num_dst, std::vector<Index> offsets, std::vector<Index> src,
                                std::vector<Index> edge_ids = {}, RowMatrix<Scalar> edge_attr = {});

  Index num_src() const noexcept { return num_src_; }
  Index num_dst() const noexcept { return num_dst_; }
  Index num_edges() const noexcept { return static_cast<Index>(src_.size()); }

  /// num_dst + 1 offsets; the in-edges of destination d are [offsets()[d], offsets()[d+1]).
  std::span<const Index> offsets() const noexcept { return offsets_; }
  /// Source node of each edge, CSC order.
  std::span<const Index> src() const noexcept { return src_; }
  /// Destination node of each edge, CSC order (non-decreasing). Together with src() this is the COO view.
  std::span<const Index> dst() const noexcept { return dst_; }
  /// Position of each edge in the edge list it was built from.
  std::span<const Index> edge_ids() const noexcept { return edge_ids_; }
  /// E x A attributes, CSC order (A may be 0). Values are mutable, the shape is not.
  const RowMatrix<Scalar>& edge_attr() const noexcept { return edge_attr_; }
  RowMatrix<Scalar>& edge_attr() noexcept { return edge_attr_; }

  Index in_degree(Index d) const {
    return offsets_[static_cast<std::size_t>(d) + 1] - offsets_[static_cast<std::size_t>(d)];
  }
  /// Sources of the in-edges of destination d.
  std::span<const Index> in_sources(Index d) const {
    return std::span<const Index>(src_).subspan(static_cast<std::size_t>(offsets_[static_cast<std::size_t>(d)]),
                                                static_cast<std::size_t>(in_degree(d)));
  }

  /// Builds the source-major mirror (O(E + num_src)). Returned by value; cache it if you need it repeatedly.
  CsrMirror csr() const;

  /// Checks every structural invariant. Throws GraphError naming `relation_name` and the offending index:
  /// offsets size and monotonicity, source indices in range, array lengths, destination order.
  void validate(std::string_view relation_name) const;

private:
  void fill_dst_from_offsets() {
    dst_.resize(src_.size());
    for (Index d = 0; d < num_dst_; ++d)
      for (Index k = offsets_[static_cast<std::size_t>(d)]; k < offsets_[static_cast<std::size_t>(d) + 1]; ++k)
        dst_[static_cast<std::size_t>(k)] = d;
  }

  Index num_src_ = 0;
  Index num_dst_ = 0;
  std::vector<Index> offsets_ = {0};
  std::vector<Index> src_, dst_, edge_ids_;
  RowMatrix<Scalar> edge_attr_;
};

// Bodies of the longer members, after the class so that the class reads as its contract and so that, with
// DYNGRAPH_COMPILED, the extern instantiations below are not compiled again in every translation unit (GCC
// instantiates member functions defined in the class body to inline them even when the class is extern).

template <class Scalar>
RelationStore<Scalar> RelationStore<Scalar>::from_edges(Index num_src, Index num_dst, std::span<const Index> src,
                                                        std::span<const Index> dst, RowMatrix<Scalar> edge_attr) {
  if (num_src < 0 || num_dst < 0) throw GraphError("RelationStore: negative node count");
  if (src.size() != dst.size())
    detail::throw_message<GraphError>(
        {"RelationStore: ", src.size(), " source indices but ", dst.size(), " destination indices"});
  const Index e_count = static_cast<Index>(src.size());
  if (edge_attr.size() == 0) edge_attr.resize(e_count, edge_attr.cols());
  if (edge_attr.rows() != e_count)
    detail::throw_message<GraphError>(
        {"RelationStore: ", edge_attr.rows(), " edge attribute rows for ", e_count, " edges"});
  for (Index e = 0; e < e_count; ++e) {
    const Index s = src[static_cast<std::size_t>(e)], d = dst[static_cast<std::size_t>(e)];
    if (s < 0 || s >= num_src || d < 0 || d >= num_dst)
      detail::throw_message<GraphError>({"RelationStore: edge ", e, " (", s, " -> ", d, ") is out of range for ",
                                         num_src, " sources and ", num_dst, " destinations"});
  }
  RelationStore r;
  r.num_src_ = num_src;
  r.num_dst_ = num_dst;
  // Edges in (destination, source) order, ties in input order: a counting sort by source, then a stable
  // counting sort of that order by destination (no comparison sort, so no std::stable_sort to instantiate).
  std::vector<Index> by_src(static_cast<std::size_t>(e_count));
  {
    std::vector<Index> cursor(static_cast<std::size_t>(num_src) + 1, 0);
    for (Index s : src) ++cursor[static_cast<std::size_t>(s) + 1];
    std::partial_sum(cursor.begin(), cursor.end(), cursor.begin());
    for (Index e = 0; e < e_count; ++e)
      by_src[static_cast<std::size_t>(cursor[static_cast<std::size_t>(src[static_cast<std::size_t>(e)])]++)] = e;
  }
  r.offsets_.assign(static_cast<std::size_t>(num_dst) + 1, 0);
  for (Index d : dst) ++r.offsets_[static_cast<std::size_t>(d) + 1];
  std::partial_sum(r.offsets_.begin(), r.offsets_.end(), r.offsets_.begin());
  std::vector<Index> cursor(r.offsets_.begin(), r.offsets_.end() - 1);
  r.edge_ids_.resize(static_cast<std::size_t>(e_count));
  for (const Index e : by_src)
    r.edge_ids_[static_cast<std::size_t>(cursor[static_cast<std::size_t>(dst[static_cast<std::size_t>(e)])]++)] = e;
  r.src_.resize(static_cast<std::size_t>(e_count));
  r.edge_attr_.resize(e_count, edge_attr.cols());
  for (Index k = 0; k < e_count; ++k) {
    const Index e = r.edge_ids_[static_cast<std::size_t>(k)];
    r.src_[static_cast<std::size_t>(k)] = src[static_cast<std::size_t>(e)];
    r.edge_attr_.row(k) = edge_attr.row(e);
  }
  r.fill_dst_from_offsets();
  return r;
}

template <class Scalar>
RelationStore<Scalar> RelationStore<Scalar>::from_csc(Index num_src, Index num_dst, std::vector<Index> offsets,
                                                      std::vector<Index> src, std::vector<Index> edge_ids,
                                                      RowMatrix<Scalar> edge_attr) {
  RelationStore r;
  r.num_src_ = num_src;
  r.num_dst_ = num_dst;
  r.offsets_ = std::move(offsets);
  r.src_ = std::move(src);
  r.edge_ids_ = std::move(edge_ids);
  if (r.edge_ids_.empty()) {
    r.edge_ids_.resize(r.src_.size());
    std::iota(r.edge_ids_.begin(), r.edge_ids_.end(), Index{0});
  }
  r.edge_attr_ = std::move(edge_attr);
  if (r.edge_attr_.size() == 0) r.edge_attr_.resize(static_cast<Index>(r.src_.size()), r.edge_attr_.cols());
  // Derive dst() only from well-formed offsets; validate() reports malformed ones.
  const bool well_formed = r.offsets_.size() == static_cast<std::size_t>(num_dst) + 1 && r.offsets_.front() == 0 &&
                           std::is_sorted(r.offsets_.begin(), r.offsets_.end()) &&
                           r.offsets_.back() == r.num_edges();
  if (well_formed) r.fill_dst_from_offsets();
  return r;
}

template <class Scalar>
CsrMirror RelationStore<Scalar>::csr() const {
  CsrMirror m;
  m.offsets.assign(static_cast<std::size_t>(num_src_) + 1, 0);
  for (Index s : src_) ++m.offsets[static_cast<std::size_t>(s) + 1];
  std::partial_sum(m.offsets.begin(), m.offsets.end(), m.offsets.begin());
  std::vector<Index> cursor(m.offsets.begin(), m.offsets.end() - 1);
  m.dst.resize(src_.size());
  m.csc_edge.resize(src_.size());
  // CSC order is destination-ascending, so each source's out-edges come out sorted by destination.
  for (std::size_t k = 0; k < src_.size(); ++k) {
    const auto slot = static_cast<std::size_t>(cursor[static_cast<std::size_t>(src_[k])]++);
    m.dst[slot] = dst_[k];
    m.csc_edge[slot] = static_cast<Index>(k);
  }
  return m;
}

template <class Scalar>
void RelationStore<Scalar>::validate(std::string_view relation_name) const {
  auto fail = [&](std::initializer_list<detail::MessagePiece> what) {
    detail::throw_message<GraphError>({"relation ", relation_name, ": "}, what);
  };
  if (offsets_.size() != static_cast<std::size_t>(num_dst_) + 1)
    fail({offsets_.size(), " offsets for ", num_dst_, " destinations (expected num_dst + 1)"});
  if (offsets_.front() != 0) fail({"offsets[0] is ", offsets_.front(), ", expected 0"});
  for (Index d = 0; d < num_dst_; ++d)
    if (offsets_[static_cast<std::size_t>(d) + 1] < offsets_[static_cast<std::size_t>(d)])
      fail({"offsets decrease at destination ", d});
  if (offsets_.back() != num_edges())
    fail({"offsets end at ", offsets_.back(), " but there are ", num_edges(), " edges"});
  if (dst_.size() != src_.size() || edge_ids_.size() != src_.size() || edge_attr_.rows() != num_edges())
    fail({"per-edge arrays have different lengths"});
  for (Index e = 0; e < num_edges(); ++e) {
    const Index s = src_[static_cast<std::size_t>(e)];
    if (s < 0 || s >= num_src_)
      fail({"edge ", e, " has source ", s, ", out of range for ", num_src_, " source nodes (dangling edge)"});
  }
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_CORE_RELATION_STORE(PREFIX, Scalar) \
  PREFIX template class RelationStore<Scalar>;
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_CORE_RELATION_STORE)

}  // namespace dyngraph
