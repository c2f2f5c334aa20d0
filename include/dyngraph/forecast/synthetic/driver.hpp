#pragma once
/// \file
/// Behaviour parameters of the synthetic agents and the Intelligent Driver Model (Treiber, Hennecke, Helbing
/// 2000). Every driver draws its own parameters, so two vehicles in the same situation may act differently
/// (accept a gap or wait, overtake or stay). Metres, seconds, m/s, m/s^2. Pure functions.

#include <algorithm>
#include <cmath>

#include "dyngraph/forecast/synthetic/random.hpp"
#include "dyngraph/util/compiled_functions.hpp"

namespace dyngraph::forecast::synthetic {

/// Vehicle classes and their box sizes (length x width, metres).
enum class VehicleClass { Car, Van, Truck };

/// One driver and vehicle.
struct DriverParams {
  VehicleClass vehicle_class = VehicleClass::Car;
  double length = 4.5, width = 1.8;  ///< box, metres
  double speed_factor = 1.0;         ///< desired speed as a fraction of the speed limit
  double time_headway = 1.5;         ///< IDM T, seconds
  double min_gap = 2.0;              ///< IDM s0, metres (bumper to bumper at standstill)
  double max_accel = 1.5;            ///< IDM a, m/s^2
  double comfort_decel = 2.0;        ///< IDM b, m/s^2 (positive)
  double critical_gap = 2.0;         ///< gap acceptance: seconds of margin wanted before a priority vehicle
  double politeness = 0.2;           ///< MOBIL p
  double lane_change_threshold = 0.3;  ///< MOBIL a_thr, m/s^2
  double lane_change_duration = 4.0;   ///< seconds for the lateral move at the current speed
};

/// Draws a driver: class (75 % car, 17 % van, 8 % truck; `trucks` false gives cars and vans only), box size and
/// behaviour parameters. The IDM ranges follow Treiber and Kesting's typical values with a spread.
DYNGRAPH_DECL DriverParams sample_driver(Rng& rng, bool trucks = true)
#if DYNGRAPH_FUNCTION_BODIES
{
  DriverParams d;
  const double u = rng.uniform();
  if (u < 0.75) {
    d.vehicle_class = VehicleClass::Car;
    d.length = rng.uniform(3.9, 5.0);
    d.width = rng.uniform(1.7, 1.95);
  } else if (u < 0.92 || !trucks) {
    d.vehicle_class = VehicleClass::Van;
    d.length = rng.uniform(5.0, 6.0);
    d.width = rng.uniform(1.95, 2.2);
  } else {
    d.vehicle_class = VehicleClass::Truck;
    d.length = rng.uniform(8.0, 12.0);
    d.width = rng.uniform(2.4, 2.55);
  }
  const bool heavy = d.vehicle_class == VehicleClass::Truck;
  d.speed_factor = heavy ? rng.uniform(0.75, 0.9) : rng.normal(1.0, 0.1, 0.8, 1.2);
  d.time_headway = rng.uniform(1.0, 2.0);
  d.min_gap = rng.uniform(1.5, 3.0);
  d.max_accel = heavy ? rng.uniform(0.6, 1.0) : rng.uniform(1.0, 2.2);
  d.comfort_decel = rng.uniform(1.5, 2.5);
  d.critical_gap = rng.uniform(0.8, 3.5);
  d.politeness = rng.uniform(0.0, 0.5);
  d.lane_change_threshold = rng.uniform(0.1, 0.5);
  d.lane_change_duration = rng.uniform(3.0, 5.0);
  return d;
}
#else
;
#endif

/// Hard braking limit of the behaviour model (m/s^2, positive); the safety check handles anything beyond.
inline constexpr double kMaxBraking = 8.0;

/// IDM acceleration (m/s^2) at speed v with desired speed v0, following a leader at bumper-to-bumper `gap`
/// metres driving at `leader_speed`. Pass gap = +infinity for a free road. Bounded below by -kMaxBraking.
DYNGRAPH_DECL double idm_acceleration(const DriverParams& d, double v, double v0, double gap, double leader_speed)
#if DYNGRAPH_FUNCTION_BODIES
{
  const double r = v / std::max(v0, 0.1);
  const double free = 1.0 - (r * r) * (r * r);
  double interaction = 0.0;
  if (std::isfinite(gap)) {
    const double dv = v - leader_speed;
    const double desired = d.min_gap + std::max(0.0, v * d.time_headway + v * dv / (2 * std::sqrt(d.max_accel * d.comfort_decel)));
    const double g = std::max(gap, 0.1);
    interaction = (desired / g) * (desired / g);
  }
  return std::max(-kMaxBraking, d.max_accel * (free - interaction));
}
#else
;
#endif

}  // namespace dyngraph::forecast::synthetic
