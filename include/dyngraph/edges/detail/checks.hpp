#pragma once
/// \file
/// Argument checks shared by the edge builders. Every failure is an InputError whose "file" is the builder's
/// name and whose field names the offending argument (and row), e.g.
/// "radius_edges: dst_coords row 3: x is nan; expected finite coordinates in metres".

#include <cmath>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "dyngraph/util/error.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph::detail {

[[noreturn]] inline void argument_error(std::string_view builder, std::string field, std::string problem) {
  throw InputError(std::string(builder), InputError::Location::none(), std::move(field), std::move(problem));
}

/// Throws unless every coordinate of `coords` (rows numbered from `first_row` in messages) is finite.
template <class Rows>
void check_finite_coordinates(std::string_view builder, std::string_view field, const Rows& coords,
                              Index first_row = 0) {
  const Index n = coords.rows();
  for (Index i = 0; i < n; ++i) {
    for (int c = 0; c < 2; ++c) {
      const double v = coords(i, c);
      if (!std::isfinite(v)) {
        argument_error(builder, std::string(field) + " row " + std::to_string(first_row + i),
                       std::string(c == 0 ? "x" : "y") + " is " + std::to_string(v) +
                           "; expected finite coordinates in metres");
      }
    }
  }
}

/// Throws unless `value` is a finite, non-negative number of metres.
inline void check_length(std::string_view builder, std::string_view field, double value) {
  if (!std::isfinite(value) || value < 0.0) {
    argument_error(builder, std::string(field),
                   "is " + std::to_string(value) + "; expected a finite length >= 0 in metres");
  }
}

/// Throws if a neighbour cap is negative.
inline void check_max_neighbors(std::string_view builder, std::optional<Index> max_neighbors) {
  if (max_neighbors && *max_neighbors < 0) {
    argument_error(builder, "max_neighbors", "is " + std::to_string(*max_neighbors) + "; expected >= 0 or none");
  }
}

}  // namespace dyngraph::detail
