#pragma once
/// \file
/// Argument checks shared by the edge builders. Every failure is an InputError whose "file" is the builder's
/// name and whose field names the offending argument (and row), e.g.
/// "radius_edges: dst_coords row 3: x is nan; expected finite coordinates in metres".

#include <cmath>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "dyngraph/util/error.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph::detail {

[[noreturn, gnu::cold, gnu::noinline]] inline void argument_error(std::string_view builder, std::string field,
                                                                  std::string problem) {
  throw InputError(std::string(builder), InputError::Location::none(), std::move(field), std::move(problem));
}

/// argument_error with the field and the problem given as pieces (see error_message.hpp): the check that fails
/// only stores them, the message is built here. (Another name, not an overload: whether a braced list such as
/// {field} picks std::string or std::initializer_list differs between compilers.)
[[noreturn, gnu::cold, gnu::noinline]] inline void throw_argument_error(std::string_view builder,
                                                                        std::initializer_list<MessagePiece> field,
                                                                        std::initializer_list<MessagePiece> problem) {
  throw InputError(std::string(builder), InputError::Location::none(), message(field), message(problem));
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
        throw_argument_error(builder, {field, " row ", first_row + i},
                             {c == 0 ? "x" : "y", " is ", v, "; expected finite coordinates in metres"});
      }
    }
  }
}

/// Throws unless `value` is a finite, non-negative number of metres; `field` names it.
inline void check_length(std::string_view builder, std::string_view field, double value) {
  if (!std::isfinite(value) || value < 0.0)
    throw_argument_error(builder, {field}, {"is ", value, "; expected a finite length >= 0 in metres"});
}
/// The same for entry `index` of the array `field` (named "field[index]").
inline void check_length(std::string_view builder, std::string_view field, Index index, double value) {
  if (!std::isfinite(value) || value < 0.0)
    throw_argument_error(builder, {field, "[", index, "]"},
                         {"is ", value, "; expected a finite length >= 0 in metres"});
}

/// Throws if a neighbour cap is negative.
inline void check_max_neighbors(std::string_view builder, std::optional<Index> max_neighbors) {
  if (max_neighbors && *max_neighbors < 0) {
    throw_argument_error(builder, {"max_neighbors"}, {"is ", *max_neighbors, "; expected >= 0 or none"});
  }
}

}  // namespace dyngraph::detail
