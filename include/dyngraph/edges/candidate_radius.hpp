#pragma once
/// \file
/// Candidate-restricted radius edges: destination d tests only the sources in its own candidate list (ProgD's
/// lane->agent edges, whose candidates come from a DFS over the road graph in preprocessing). O(total
/// candidates); no spatial index is built.

#include <span>

#include "dyngraph/edges/candidate_lists.hpp"
#include "dyngraph/edges/detail/checks.hpp"
#include "dyngraph/edges/edge_list.hpp"
#include "dyngraph/edges/radius_options.hpp"

namespace dyngraph {

/// Edges src -> dst for every candidate src of destination d (list d of the CSR lists `candidate_offsets`
/// (Nd + 1) / `candidate_indices`) within `options.radius` of d; boundary rule and cap as in RadiusOptions.
/// `src_coords` is Ns x 2, `dst_coords` Nd x 2, metres. A candidate list may be unsorted or empty; an entry may
/// appear once per list. Returns a new list sorted by (dst, src). Throws InputError on malformed lists
/// (naming the offending entry), non-finite coordinates, a bad radius or cap. Pure; safe to call concurrently.
inline EdgeList candidate_radius_edges(const Coordinates& src_coords, const Coordinates& dst_coords,
                                       std::span<const Index> candidate_offsets,
                                       std::span<const Index> candidate_indices, const RadiusOptions& options) {
  constexpr std::string_view builder = "candidate_radius_edges";
  detail::check_length(builder, "radius", options.radius);
  detail::check_max_neighbors(builder, options.max_neighbors);
  detail::check_finite_coordinates(builder, "src_coords", src_coords);
  detail::check_finite_coordinates(builder, "dst_coords", dst_coords);
  const Index nd = dst_coords.rows();
  detail::check_candidate_lists(builder, candidate_offsets, candidate_indices, nd, src_coords.rows());
  const double* s = src_coords.data();
  const double* q = dst_coords.data();
  const Index* cand = candidate_indices.data();
  const Index* off = candidate_offsets.data();
  detail::EdgeListBuilder out(src_coords.rows(), nd, options.metric, options.max_neighbors);
  for (Index d = 0; d < nd; ++d) {
    const double qx = q[2 * d];
    const double qy = q[2 * d + 1];
    for (Index k = off[d]; k < off[d + 1]; ++k) {
      const Index i = cand[k];
      const double dist = distance(options.metric, s[2 * i], s[2 * i + 1], qx, qy);
      if (dist <= options.radius) out.add(i, dist);
    }
    out.finish_destination(d);
  }
  return out.take();
}

/// The same with the lists as a CandidateLists (one list per destination row).
inline EdgeList candidate_radius_edges(const Coordinates& src_coords, const Coordinates& dst_coords,
                                       const CandidateLists& candidates, const RadiusOptions& options) {
  const std::vector<Index> no_lists{0};  // a default-constructed CandidateLists holds zero lists
  const bool empty = candidates.offsets.empty() && dst_coords.rows() == 0;
  const std::span<const Index> offsets = empty ? std::span<const Index>(no_lists) : std::span<const Index>(candidates.offsets);
  return candidate_radius_edges(src_coords, dst_coords, offsets, candidates.indices, options);
}

}  // namespace dyngraph
