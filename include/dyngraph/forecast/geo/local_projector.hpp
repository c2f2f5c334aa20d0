#pragma once
/// \file
/// Local metric frame of a lanelet2 map: the UTM projection of the zone that contains a reference origin, shifted
/// so the origin maps to (0, 0). This is what lanelet2's UtmProjector(Origin(lat0, lon0)) computes and what the
/// INTERACTION tracks use with origin (0, 0): zone 31 (central meridian 3 degrees E), x = E - E(0, 0) with
/// E(0, 0) = 166021.4431 m, y = N. Value type; const calls are thread-safe.

#include <cmath>

#include <Eigen/Core>

#include "dyngraph/forecast/geo/transverse_mercator.hpp"

namespace dyngraph::forecast::geo {

/// The UTM zone (1..60) whose 6-degree band contains `lon_deg` (longitude wrapped to [-180, 180)).
inline int utm_zone_of(double lon_deg) {
  const double lon = std::remainder(lon_deg, 360.0);
  const double wrapped = lon >= 180.0 ? lon - 360.0 : lon;
  const int zone = static_cast<int>(std::floor((wrapped + 180.0) / 6.0)) + 1;
  return zone > 60 ? 60 : zone;
}

class LocalProjector {
public:
  /// Origin (degrees). The zone is the UTM zone of lon0, the hemisphere that of lat0 (lat0 >= 0 is north).
  explicit LocalProjector(LatLon origin = {0.0, 0.0})
      : origin_(origin), tm_(TransverseMercator::utm(utm_zone_of(origin.lon), origin.lat < 0)),
        offset_(tm_.forward(origin)) {}

  LatLon origin() const noexcept { return origin_; }
  const TransverseMercator& projection() const noexcept { return tm_; }
  /// Easting/northing (metres) of the origin: what to_local subtracts.
  EastNorth offset() const noexcept { return offset_; }

  /// Degrees to local metres (x east, y north). Throws dyngraph::Error outside the projection's domain.
  Eigen::Vector2d to_local(LatLon p) const {
    const EastNorth en = tm_.forward(p);
    return {en.easting - offset_.easting, en.northing - offset_.northing};
  }
  /// Local metres to degrees; the exact inverse of to_local.
  LatLon to_geo(const Eigen::Vector2d& xy) const {
    return tm_.inverse({xy.x() + offset_.easting, xy.y() + offset_.northing});
  }

private:
  LatLon origin_;
  TransverseMercator tm_;
  EastNorth offset_;
};

}  // namespace dyngraph::forecast::geo
