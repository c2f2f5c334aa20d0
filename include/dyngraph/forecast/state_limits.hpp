#pragma once
/// \file
/// The one plausibility rule every reader of agent states applies (INTERACTION CSVs, AV2 parquet, submission
/// CSVs, AV2 predictions JSON), so a value one format refuses is refused by all: positions, velocities,
/// headings and box sizes must be finite and within bounds no real recording reaches. The bounds are generous
/// on purpose (a refused real file is worse than a late error); what they catch is garbage: NaN, infinities,
/// 1e308 from a flipped byte, a zero or negative box.

#include "dyngraph/util/compiled_functions.hpp"
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

namespace dyngraph::forecast {

/// Largest |x| or |y| accepted, metres. UTM eastings/northings (the largest coordinates any of the datasets
/// use) stay below 1e7 m.
inline constexpr double kMaxAbsCoordinate = 1e7;
/// Largest |vx| or |vy| accepted, m/s (about three times the speed of sound).
inline constexpr double kMaxAbsVelocity = 1e3;
/// Largest |heading| accepted, radians: any of the usual conventions ((-pi, pi], [0, 2 pi)) with margin.
inline constexpr double kMaxAbsHeading = 4 * 3.14159265358979323846;
/// Largest box length or width accepted, metres (boxes must also be > 0).
inline constexpr double kMaxBoxSize = 100.0;

/// What a state value is, for the rule and the message.
enum class StateQuantity { Position, Velocity, Heading, BoxSize };

/// Why `value` is not a plausible `quantity` ("nan is not finite", "1e+308 is outside -1e7..1e7 m"), or nullopt
/// when it is. Callers that allow a missing value (NaN box of a pedestrian) test for NaN before calling.
DYNGRAPH_DECL std::optional<std::string> state_value_problem(StateQuantity quantity, double value)
#if DYNGRAPH_FUNCTION_BODIES
{
  auto number = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return std::string(buf);
  };
  if (!std::isfinite(value)) return number(value) + " is not finite";
  switch (quantity) {
    case StateQuantity::Position:
      if (std::abs(value) > kMaxAbsCoordinate) return number(value) + " is outside -1e7..1e7 m";
      break;
    case StateQuantity::Velocity:
      if (std::abs(value) > kMaxAbsVelocity) return number(value) + " is outside -1000..1000 m/s";
      break;
    case StateQuantity::Heading:
      if (std::abs(value) > kMaxAbsHeading) return number(value) + " is outside -4 pi..4 pi rad";
      break;
    case StateQuantity::BoxSize:
      if (!(value > 0) || value > kMaxBoxSize) return number(value) + " is not a box size in (0, 100] m";
      break;
  }
  return std::nullopt;
}
#else
;
#endif

}  // namespace dyngraph::forecast
