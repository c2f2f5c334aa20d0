// Transverse Mercator / UTM projection: published coordinates, symmetries, the scale factor and exact inverses.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

#include "dyngraph/forecast/geo/local_projector.hpp"
#include "dyngraph/forecast/geo/transverse_mercator.hpp"

using namespace dyngraph::forecast::geo;

TEST_CASE("UTM zone arithmetic") {
  CHECK(utm_zone_of(0.0) == 31);
  CHECK(utm_zone_of(2.999) == 31);
  CHECK(utm_zone_of(6.0) == 32);
  CHECK(utm_zone_of(-180.0) == 1);
  CHECK(utm_zone_of(179.9) == 60);
  CHECK(utm_zone_of(-0.1) == 30);
  CHECK(TransverseMercator::utm(31).central_meridian() == 3.0);
  CHECK_THROWS_AS(TransverseMercator::utm(0), dyngraph::Error);
}

TEST_CASE("the origin offset of zone 31 is E(0, 0) = 166021.4431 m, N(0, 0) = 0") {
  const LocalProjector proj;
  CHECK(std::abs(proj.offset().easting - 166021.4431) < 1e-4);
  CHECK(std::abs(proj.offset().northing) < 1e-9);
  const Eigen::Vector2d o = proj.to_local({0.0, 0.0});
  CHECK(o.norm() == 0.0);
}

TEST_CASE("published UTM coordinates (WGS84)") {
  // GeographicLib's GeoConvert manual gives "33.3 44.4" and "38n 444140.54 3684706.36" as the same point
  // (printed to the centimetre).
  const auto zone38 = TransverseMercator::utm(38);
  const EastNorth a = zone38.forward({33.3, 44.4});
  CHECK(std::abs(a.easting - 444140.54) < 0.006);
  CHECK(std::abs(a.northing - 3684706.36) < 0.006);
  const LatLon b = zone38.inverse({444140.54, 3684706.36});
  CHECK(std::abs(b.lat - 33.3) < 1e-7);
  CHECK(std::abs(b.lon - 44.4) < 1e-7);
  // A point on the central meridian: easting is the false easting exactly.
  CHECK(std::abs(TransverseMercator::utm(31).forward({45.0, 3.0}).easting - 500000.0) < 1e-9);
}

TEST_CASE("symmetry about the central meridian and the equator") {
  const auto tm = TransverseMercator::utm(31);
  for (double lat : {0.0, 0.01, 12.5, 48.1, 70.0})
    for (double d : {0.001, 0.5, 2.9, 3.0}) {
      const EastNorth east = tm.forward({lat, 3.0 + d}), west = tm.forward({lat, 3.0 - d});
      CHECK(std::abs((east.easting - 500000.0) + (west.easting - 500000.0)) < 1e-8);
      CHECK(std::abs(east.northing - west.northing) < 1e-8);
      const EastNorth south = tm.forward({-lat, 3.0 + d});
      CHECK(std::abs(south.northing + east.northing) < 1e-8);
      CHECK(std::abs(south.easting - east.easting) < 1e-8);
    }
}

TEST_CASE("point scale factor: k0 on the central meridian, about 1.00097 three degrees away") {
  const auto tm = TransverseMercator::utm(31);
  const double a = Ellipsoid::wgs84().a;
  const double h = 1e-4;  // degrees; central difference along the equator, where the parallel radius is a
  auto k_at = [&](double lon) {
    const double de = tm.forward({0.0, lon + h}).easting - tm.forward({0.0, lon - h}).easting;
    return de / (a * 2 * h * std::numbers::pi / 180.0);
  };
  CHECK(std::abs(k_at(3.0) - 0.9996) < 1e-9);
  // Snyder's series for k on the equator (A = dlon, C = e'^2, T = 0), an independent closed form:
  // k = k0 [1 + (1 + C) A^2 / 2 + (5 + 42 C + 13 C^2 - 28 e'^2) A^4 / 24 + 61 A^6 / 720].
  const double f = Ellipsoid::wgs84().f, e2 = f * (2 - f), ep2 = e2 / (1 - e2);
  const double A = 3.0 * std::numbers::pi / 180.0, C = ep2;
  const double snyder = 0.9996 * (1 + (1 + C) * A * A / 2 + (5 + 42 * C + 13 * C * C - 28 * ep2) * std::pow(A, 4) / 24 +
                                  61 * std::pow(A, 6) / 720);
  CHECK(std::abs(k_at(0.0) - snyder) < 1e-8);
  CHECK(std::abs(k_at(0.0) - 1.00097) < 2e-5);
  CHECK(std::abs(k_at(6.0) - k_at(0.0)) < 1e-9);
  // The equirectangular shortcut is 0.1 % short over 101 m near (0, 0); the projection is not.
  const LocalProjector proj;
  const Eigen::Vector2d p = proj.to_local({0.0, 0.00090640957}) - proj.to_local({0.0, 0.00000897435});
  CHECK(std::abs(p.x() - 100.0) < 1e-4);
}

TEST_CASE("inverse(forward(p)) restores p to better than 1e-9 degrees, and forward(inverse(q)) restores q") {
  const auto tm = TransverseMercator::utm(31);
  for (double lat = -80.0; lat <= 84.0; lat += 7.3)
    for (double dlon = -20.0; dlon <= 20.0; dlon += 2.7) {
      const LatLon p{lat, 3.0 + dlon};
      const LatLon back = tm.inverse(tm.forward(p));
      CHECK(std::abs(back.lat - p.lat) < 1e-9);
      CHECK(std::abs(back.lon - p.lon) < 1e-9);
    }
  const LocalProjector proj;
  for (double x = -2000.0; x <= 2000.0; x += 333.3)
    for (double y = -1500.0; y <= 1500.0; y += 271.1) {
      const Eigen::Vector2d q(x, y);
      CHECK((proj.to_local(proj.to_geo(q)) - q).norm() < 1e-8);
      const LatLon g = proj.to_geo(q);
      const LatLon g2 = proj.to_geo(proj.to_local(g));
      CHECK(std::abs(g2.lat - g.lat) < 1e-12);
      CHECK(std::abs(g2.lon - g.lon) < 1e-12);
    }
}

TEST_CASE("projection rejects input outside its domain") {
  const auto tm = TransverseMercator::utm(31);
  CHECK_THROWS_AS(tm.forward({90.0, 3.0}), dyngraph::Error);
  CHECK_THROWS_AS(tm.forward({std::nan(""), 3.0}), dyngraph::Error);
  CHECK_THROWS_AS(tm.forward({10.0, 100.0}), dyngraph::Error);
  CHECK_THROWS_AS(tm.inverse({INFINITY, 0.0}), dyngraph::Error);
}
