#pragma once
/// \file
/// Ellipsoidal transverse Mercator projection (Gauss-Krüger) with the Krüger n-series to sixth order in the
/// third flattening n, after C. F. F. Karney, "Transverse Mercator with an accuracy of a few nanometers",
/// J. Geodesy 85 (2011). Accuracy is better than a micrometre within about 30 degrees of the central meridian.
/// The inverse solves for the latitude from the conformal latitude by Newton iteration, so
/// inverse(forward(p)) restores p to about 1e-14 degrees.
/// Angles are degrees at the interface; easting/northing are metres. Value types; all calls are const and
/// thread-safe.

#include <array>
#include <cmath>
#include <numbers>
#include <string>

#include "dyngraph/util/error.hpp"

namespace dyngraph::forecast::geo {

/// A reference ellipsoid: semi-major axis `a` (metres) and flattening `f`.
struct Ellipsoid {
  double a = 6378137.0;
  double f = 1.0 / 298.257223563;
  /// The WGS84 ellipsoid (a = 6378137 m, 1/f = 298.257223563).
  static Ellipsoid wgs84() { return {}; }
};

/// Geographic coordinates in degrees.
struct LatLon {
  double lat = 0, lon = 0;
};

/// Projected coordinates in metres.
struct EastNorth {
  double easting = 0, northing = 0;
};

/// A transverse Mercator projection: central meridian lon0 (degrees), scale k0 on it, false easting/northing.
class TransverseMercator {
public:
  TransverseMercator(Ellipsoid ellipsoid, double central_meridian_deg, double k0, double false_easting,
                     double false_northing)
      : lon0_(central_meridian_deg), k0_(k0), fe_(false_easting), fn_(false_northing) {
    const double f = ellipsoid.f;
    e_ = std::sqrt(f * (2 - f));
    const double n = f / (2 - f);
    const double n2 = n * n, n3 = n2 * n, n4 = n3 * n, n5 = n4 * n, n6 = n5 * n;
    rectifying_radius_ = ellipsoid.a / (1 + n) * (1 + n2 / 4 + n4 / 64 + n6 / 256);
    // Krüger series coefficients (Karney 2011, eqs. 35 and 36).
    alpha_ = {n / 2 - 2 * n2 / 3 + 5 * n3 / 16 + 41 * n4 / 180 - 127 * n5 / 288 + 7891 * n6 / 37800,
              13 * n2 / 48 - 3 * n3 / 5 + 557 * n4 / 1440 + 281 * n5 / 630 - 1983433 * n6 / 1935360,
              61 * n3 / 240 - 103 * n4 / 140 + 15061 * n5 / 26880 + 167603 * n6 / 181440,
              49561 * n4 / 161280 - 179 * n5 / 168 + 6601661 * n6 / 7257600,
              34729 * n5 / 80640 - 3418889 * n6 / 1995840,
              212378941 * n6 / 319334400};
    beta_ = {n / 2 - 2 * n2 / 3 + 37 * n3 / 96 - n4 / 360 - 81 * n5 / 512 + 96199 * n6 / 604800,
             n2 / 48 + n3 / 15 - 437 * n4 / 1440 + 46 * n5 / 105 - 1118711 * n6 / 3870720,
             17 * n3 / 480 - 37 * n4 / 840 - 209 * n5 / 4480 + 5569 * n6 / 90720,
             4397 * n4 / 161280 - 11 * n5 / 504 - 830251 * n6 / 7257600,
             4583 * n5 / 161280 - 108847 * n6 / 3991680,
             20648693 * n6 / 638668800};
  }

  /// UTM zone `zone` (1..60): WGS84, central meridian 6 zone - 183 degrees, k0 0.9996, false easting 500 km,
  /// false northing 0 (northern) or 10,000 km (southern hemisphere). Throws dyngraph::Error on a bad zone.
  static TransverseMercator utm(int zone, bool southern_hemisphere = false) {
    if (zone < 1 || zone > 60) throw Error("UTM zone " + std::to_string(zone) + " is not in 1..60");
    return TransverseMercator(Ellipsoid::wgs84(), 6.0 * zone - 183.0, 0.9996, 500000.0,
                              southern_hemisphere ? 10000000.0 : 0.0);
  }

  double central_meridian() const noexcept { return lon0_; }
  double k0() const noexcept { return k0_; }

  /// Latitude/longitude (degrees, |lat| < 90, within 90 degrees of the central meridian) to easting/northing
  /// (metres). Throws dyngraph::Error outside that domain or on non-finite input.
  EastNorth forward(LatLon p) const {
    if (!std::isfinite(p.lat) || !std::isfinite(p.lon) || std::abs(p.lat) >= 90.0)
      throw Error("transverse Mercator: latitude " + std::to_string(p.lat) + " / longitude " + std::to_string(p.lon) +
                  " outside the projection's domain");
    const double dlon = std::remainder(p.lon - lon0_, 360.0);
    if (std::abs(dlon) >= 90.0)
      throw Error("transverse Mercator: longitude " + std::to_string(p.lon) + " is 90 degrees or more from the " +
                  "central meridian");
    const double phi = p.lat * deg_, lam = dlon * deg_;
    const double s = std::sin(phi);
    const double t = std::sinh(std::atanh(s) - e_ * std::atanh(e_ * s));  // tan of the conformal latitude
    const double xi_p = std::atan2(t, std::cos(lam));
    const double eta_p = std::atanh(std::sin(lam) / std::sqrt(1 + t * t));
    double xi = xi_p, eta = eta_p;
    for (int j = 1; j <= 6; ++j) {
      const double a = alpha_[static_cast<std::size_t>(j - 1)];
      xi += a * std::sin(2 * j * xi_p) * std::cosh(2 * j * eta_p);
      eta += a * std::cos(2 * j * xi_p) * std::sinh(2 * j * eta_p);
    }
    return {fe_ + k0_ * rectifying_radius_ * eta, fn_ + k0_ * rectifying_radius_ * xi};
  }

  /// Easting/northing (metres) to latitude/longitude (degrees), the exact inverse of forward().
  /// Throws dyngraph::Error on non-finite input.
  LatLon inverse(EastNorth q) const {
    if (!std::isfinite(q.easting) || !std::isfinite(q.northing))
      throw Error("transverse Mercator: non-finite easting/northing");
    const double xi = (q.northing - fn_) / (k0_ * rectifying_radius_);
    const double eta = (q.easting - fe_) / (k0_ * rectifying_radius_);
    double xi_p = xi, eta_p = eta;
    for (int j = 1; j <= 6; ++j) {
      const double b = beta_[static_cast<std::size_t>(j - 1)];
      xi_p -= b * std::sin(2 * j * xi) * std::cosh(2 * j * eta);
      eta_p -= b * std::cos(2 * j * xi) * std::sinh(2 * j * eta);
    }
    // The series inverse is accurate to ~1e-9 m; polish (xi', eta') so that forward() reproduces q exactly.
    for (int it = 0; it < 2; ++it) {
      double fxi = xi_p, feta = eta_p;
      double d11 = 1, d12 = 0;  // Jacobian of the forward series d(xi,eta)/d(xi',eta') (Cauchy-Riemann form)
      for (int j = 1; j <= 6; ++j) {
        const double a = alpha_[static_cast<std::size_t>(j - 1)];
        const double c2 = std::cos(2 * j * xi_p), s2 = std::sin(2 * j * xi_p);
        const double ch = std::cosh(2 * j * eta_p), sh = std::sinh(2 * j * eta_p);
        fxi += a * s2 * ch;
        feta += a * c2 * sh;
        d11 += 2 * j * a * c2 * ch;
        d12 += 2 * j * a * s2 * sh;
      }
      // J = [[d11, d12], [-d12, d11]]; solve J * delta = residual.
      const double rxi = xi - fxi, reta = eta - feta;
      const double det = d11 * d11 + d12 * d12;
      xi_p += (d11 * rxi - d12 * reta) / det;
      eta_p += (d12 * rxi + d11 * reta) / det;
    }
    const double lam = std::atan2(std::sinh(eta_p), std::cos(xi_p));
    const double tau_p = std::sin(xi_p) / std::hypot(std::sinh(eta_p), std::cos(xi_p));  // tan(conformal lat)
    return {std::atan(tau_from_conformal(tau_p)) / deg_, lon0_ + lam / deg_};
  }

private:
  /// Solves tau' = sinh(asinh(tau) - e atanh(e tau / sqrt(1 + tau^2))) for tau = tan(lat) by Newton.
  double tau_from_conformal(double tau_p) const {
    const double e2m = 1 - e_ * e_;
    double tau = tau_p / e2m;
    for (int it = 0; it < 6; ++it) {
      const double sq = std::sqrt(1 + tau * tau);
      const double sig = std::sinh(e_ * std::atanh(e_ * tau / sq));
      const double taupa = std::sqrt(1 + sig * sig) * tau - sig * sq;
      const double dtau = (tau_p - taupa) * (1 + e2m * tau * tau) /
                          (e2m * std::sqrt(1 + taupa * taupa) * sq);
      tau += dtau;
      if (std::abs(dtau) <= 1e-15 * std::max(1.0, std::abs(tau))) break;
    }
    return tau;
  }

  static constexpr double deg_ = std::numbers::pi / 180.0;
  double lon0_, k0_, fe_, fn_;
  double e_ = 0, rectifying_radius_ = 0;
  std::array<double, 6> alpha_{}, beta_{};
};

}  // namespace dyngraph::forecast::geo
