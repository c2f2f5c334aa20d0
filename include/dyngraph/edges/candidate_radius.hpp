#pragma once
/// \file
/// Candidate-restricted radius edges: destination d tests only the sources in its own candidate list (ProgD's
/// lane->agent edges, whose candidates come from a DFS over the road graph in preprocessing). O(total
/// candidates); no spatial index is built.

#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "dyngraph/edges/candidate_lists.hpp"
#include "dyngraph/edges/detail/checks.hpp"
#include "dyngraph/edges/edge_list.hpp"
#include "dyngraph/edges/radius_options.hpp"
#include "dyngraph/util/compiled_functions.hpp"

namespace dyngraph {

/// Edges src -> dst for every candidate src of destination d (list d of the CSR lists `candidate_offsets`
/// (Nd + 1) / `candidate_indices`) within `options.radius` of d; boundary rule and cap as in RadiusOptions.
/// `src_coords` is Ns x 2, `dst_coords` Nd x 2, metres. A candidate list may be unsorted or empty; an entry may
/// appear once per list. Returns a new list sorted by (dst, src). Throws InputError on malformed lists
/// (naming the offending entry), a non-finite coordinate of a destination or of a candidate source (source rows
/// no list references are never read), a bad radius or cap. O(Nd + candidates). Pure; safe to call concurrently.
DYNGRAPH_DECL EdgeList candidate_radius_edges(const Coordinates& src_coords, const Coordinates& dst_coords,
                                       std::span<const Index> candidate_offsets,
                                       std::span<const Index> candidate_indices, const RadiusOptions& options)
#if DYNGRAPH_FUNCTION_BODIES
{
  constexpr std::string_view builder = "candidate_radius_edges";
  detail::check_length(builder, "radius", options.radius);
  detail::check_max_neighbors(builder, options.max_neighbors);
  detail::check_finite_coordinates(builder, "dst_coords", dst_coords);
  const Index ns = src_coords.rows();
  const Index nd = dst_coords.rows();
  detail::check_candidate_offsets(builder, candidate_offsets, nd, candidate_indices.size());
  // One pass: entries are range-checked, sources checked for finite coordinates only where a distance is not
  // finite, and lists that are not strictly increasing checked for repeats. The work is O(candidates), not
  // O(num_src): a scenario's lane set is not rescanned per snapshot.
  const double* s = src_coords.data();
  const double* q = dst_coords.data();
  const Index* cand = candidate_indices.data();
  const Index* off = candidate_offsets.data();
  const double r = options.radius;
  std::vector<Index> last_seen;
  detail::EdgeListBuilder out(ns, nd, options.metric, options.max_neighbors);
  for (Index d = 0; d < nd; ++d) {
    const double qx = q[2 * d];
    const double qy = q[2 * d + 1];
    bool increasing = true;
    Index previous = -1;
    for (Index k = off[d]; k < off[d + 1]; ++k) {
      const Index i = cand[k];
      if (i < 0 || i >= ns) detail::candidate_index_error(builder, k, i, d, ns);
      increasing = increasing && i > previous;
      previous = i;
      const double dist = distance(options.metric, s[2 * i], s[2 * i + 1], qx, qy);
      if (within_radius(dist, r, options.boundary)) {
        out.add(i, dist);
      } else if (!std::isfinite(dist)) {  // a NaN or infinite source (finite ones may only overflow: no edge)
        detail::check_finite_coordinates(builder, "src_coords", src_coords.middleRows(i, 1), i);
      }
    }
    if (!increasing) {
      if (last_seen.empty()) last_seen.assign(static_cast<std::size_t>(ns), -1);
      detail::check_unique_in_list(builder, candidate_indices, off[d], off[d + 1], d, last_seen);
    }
    out.finish_destination(d);
  }
  return out.take();
}
#else
;
#endif

/// The same with the lists as a CandidateLists (one list per destination row).
inline EdgeList candidate_radius_edges(const Coordinates& src_coords, const Coordinates& dst_coords,
                                       const CandidateLists& candidates, const RadiusOptions& options) {
  const std::vector<Index> no_lists{0};  // a default-constructed CandidateLists holds zero lists
  const bool empty = candidates.offsets.empty() && dst_coords.rows() == 0;
  const std::span<const Index> offsets = empty ? std::span<const Index>(no_lists) : std::span<const Index>(candidates.offsets);
  return candidate_radius_edges(src_coords, dst_coords, offsets, candidates.indices, options);
}

}  // namespace dyngraph
