#pragma once
/// \file
/// CandidateLists: one list of source indices per destination, in CSR form (offsets + indices). Input of the
/// candidate-restricted radius builder; the road-graph DFS (dyngraph/bgl/road_graph.hpp) produces them.
/// select_lists, tile_lists and concat_lists rearrange lists for batching (pure functions, new objects).

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dyngraph/edges/detail/checks.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph {

/// List i is indices[offsets[i] .. offsets[i+1]). offsets has num_lists() + 1 entries, starts at 0, never
/// decreases and ends at indices.size(). An empty CandidateLists (no offsets) has zero lists.
struct CandidateLists {
  std::vector<Index> offsets;
  std::vector<Index> indices;

  Index num_lists() const { return offsets.empty() ? 0 : static_cast<Index>(offsets.size()) - 1; }
  /// The candidates of list i (a view into `indices`, valid while this object lives and is not modified).
  std::span<const Index> list(Index i) const {
    const auto first = static_cast<std::size_t>(offsets[static_cast<std::size_t>(i)]);
    const auto last = static_cast<std::size_t>(offsets[static_cast<std::size_t>(i) + 1]);
    return std::span<const Index>(indices).subspan(first, last - first);
  }
};

/// The lists `rows[0], rows[1], ...` of `lists`, in that order (list r of the result = list rows[r]; rows may
/// repeat). Throws InputError naming the row if an entry is outside [0, lists.num_lists()).
inline CandidateLists select_lists(const CandidateLists& lists, std::span<const Index> rows) {
  CandidateLists out;
  out.offsets.reserve(rows.size() + 1);
  out.offsets.push_back(0);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    if (rows[r] < 0 || rows[r] >= lists.num_lists())
      detail::throw_argument_error("select_lists", {"rows[", r, "]"},
                                   {"is ", rows[r], "; expected a list index in [0, ", lists.num_lists(), ")"});
    const auto list = lists.list(rows[r]);
    out.indices.insert(out.indices.end(), list.begin(), list.end());
    out.offsets.push_back(static_cast<Index>(out.indices.size()));
  }
  return out;
}

/// The lists of `lists` repeated `times` times, one copy after another: times x num_lists() lists, list
/// c * num_lists() + i equal to list i. Entries are not shifted (the copies share one source set, e.g. K modes
/// over one lane graph). Throws InputError if times < 0.
inline CandidateLists tile_lists(const CandidateLists& lists, Index times) {
  if (times < 0) detail::throw_argument_error("tile_lists", {"times"}, {"is ", times, "; expected >= 0"});
  CandidateLists out;
  out.offsets.push_back(0);
  const Index n = lists.num_lists();
  out.indices.reserve(lists.indices.size() * static_cast<std::size_t>(times));
  for (Index c = 0; c < times; ++c) {
    const Index base = static_cast<Index>(out.indices.size());
    out.indices.insert(out.indices.end(), lists.indices.begin(), lists.indices.end());
    for (Index i = 1; i <= n; ++i) out.offsets.push_back(base + lists.offsets[static_cast<std::size_t>(i)]);
  }
  return out;
}

/// The lists of every part, part after part, with every entry of part p increased by index_shift[p] (collating
/// scenarios: index_shift[p] is the number of sources of the parts before p). Throws InputError if the two spans
/// differ in length.
inline CandidateLists concat_lists(std::span<const CandidateLists> parts, std::span<const Index> index_shift) {
  if (parts.size() != index_shift.size())
    detail::throw_argument_error("concat_lists", {"index_shift"},
                                 {"has ", index_shift.size(), " entries; expected one per part (", parts.size(), ")"});
  CandidateLists out;
  out.offsets.push_back(0);
  for (std::size_t p = 0; p < parts.size(); ++p) {
    const Index base = static_cast<Index>(out.indices.size());
    for (Index v : parts[p].indices) out.indices.push_back(v + index_shift[p]);
    for (Index i = 1; i <= parts[p].num_lists(); ++i) out.offsets.push_back(base + parts[p].offsets[static_cast<std::size_t>(i)]);
  }
  return out;
}

namespace detail {

/// Throws InputError unless `offsets` delimit `num_lists` CSR lists over `num_indices` entries: num_lists + 1
/// offsets, starting at 0, non-decreasing, ending at num_indices. O(num_lists).
inline void check_candidate_offsets(std::string_view builder, std::span<const Index> offsets, Index num_lists,
                                    std::size_t num_indices) {
  if (static_cast<Index>(offsets.size()) != num_lists + 1) {
    throw_argument_error(
        builder, {"candidate_offsets"},
        {"has ", offsets.size(), " entries; expected ", num_lists + 1, " (one per destination, plus one)"});
  }
  if (offsets[0] != 0) throw_argument_error(builder, {"candidate_offsets[0]"}, {"is ", offsets[0], "; expected 0"});
  for (Index i = 0; i < num_lists; ++i) {
    if (offsets[static_cast<std::size_t>(i) + 1] < offsets[static_cast<std::size_t>(i)]) {
      throw_argument_error(builder, {"candidate_offsets[", i + 1, "]"},
                           {"is ", offsets[static_cast<std::size_t>(i) + 1],
                            ", smaller than the previous offset; expected non-decreasing offsets"});
    }
  }
  if (offsets.back() != static_cast<Index>(num_indices)) {
    throw_argument_error(builder, {"candidate_offsets[", num_lists, "]"},
                         {"is ", offsets.back(), "; expected the number of candidate indices, ", num_indices});
  }
}

/// The error for entry k of `indices` (in list `list`) lying outside [0, num_items).
[[noreturn]] inline void candidate_index_error(std::string_view builder, Index k, Index value, Index list,
                                               Index num_items) {
  throw_argument_error(builder, {"candidate_indices[", k, "]"},
                       {"is ", value, " (list ", list, "); expected a source index in [0, ", num_items, ")"});
}

/// Throws unless the in-range entries [first, last) of list `list` are unique. `last_seen` (num_items entries,
/// never holding `list` on entry) marks each entry with the list it was last seen in.
inline void check_unique_in_list(std::string_view builder, std::span<const Index> indices, Index first, Index last,
                                 Index list, std::vector<Index>& last_seen) {
  for (Index k = first; k < last; ++k) {
    const Index s = indices[static_cast<std::size_t>(k)];
    if (last_seen[static_cast<std::size_t>(s)] == list) {
      throw_argument_error(
          builder, {"candidate_indices[", k, "]"},
          {"repeats source ", s, " in list ", list, "; expected each candidate at most once per list"});
    }
    last_seen[static_cast<std::size_t>(s)] = list;
  }
}

/// Throws InputError unless (offsets, indices) are `num_lists` well-formed CSR lists whose entries lie in
/// [0, num_items) and are unique within each list. Sorted lists (the DFS output) prove uniqueness by strict
/// increase; others are checked with a marker array.
inline void check_candidate_lists(std::string_view builder, std::span<const Index> offsets,
                                  std::span<const Index> indices, Index num_lists, Index num_items) {
  check_candidate_offsets(builder, offsets, num_lists, indices.size());
  std::vector<Index> last_seen;
  for (Index i = 0; i < num_lists; ++i) {
    const Index first = offsets[static_cast<std::size_t>(i)];
    const Index last = offsets[static_cast<std::size_t>(i) + 1];
    bool increasing = true;
    for (Index k = first; k < last; ++k) {
      const Index s = indices[static_cast<std::size_t>(k)];
      if (s < 0 || s >= num_items) candidate_index_error(builder, k, s, i, num_items);
      if (k > first && s <= indices[static_cast<std::size_t>(k) - 1]) increasing = false;
    }
    if (increasing) continue;
    if (last_seen.empty()) last_seen.assign(static_cast<std::size_t>(num_items), -1);
    check_unique_in_list(builder, indices, first, last, i, last_seen);
  }
}

}  // namespace detail
}  // namespace dyngraph
