#pragma once
/// \file
/// The microscopic traffic simulation behind the synthetic data set. Vehicles enter at the map's entry lanes
/// (Poisson arrivals at a rate drawn per run), pick a random route, follow their leader with the IDM, slow down
/// for lower speed limits ahead, yield at conflict zones by gap acceptance under priority rules (main road before
/// minor road, circulating traffic before entering traffic, straight before turning, pedestrians on zebra
/// crossings before vehicles), change lanes with a MOBIL-like rule (mandatory at the end of an on-ramp), and
/// leave at the exits. Pedestrians and cyclists wait at a kerb until every approaching vehicle can stop
/// comfortably, then cross. A final safety check keeps the ground truth free of collisions under the INTERACTION
/// circle model: a move that would bring two agents within the threshold (plus a margin) is not made, and the
/// agent stands still for that step (it was collision-free before, so standing still is always safe).
///
/// Kinematics: speed v and arc length s are integrated semi-implicitly (v += a dt; s += v dt); positions come
/// from the lane geometry (plus the lateral offset of a lane change), yaw is the path tangent (plus the lane
/// change slope), and the recorded velocity is the backward difference of positions, (p_t - p_{t-1}) / dt.
/// Deterministic for a given network, seed and config. Not thread-safe; run one simulation per thread.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/forecast/synthetic/driver.hpp"
#include "dyngraph/forecast/synthetic/random.hpp"
#include "dyngraph/forecast/synthetic/road_network.hpp"
#include "dyngraph/forecast/synthetic/safety.hpp"

namespace dyngraph::forecast::synthetic {

/// Knobs of one simulation run.
struct SimulationConfig {
  double dt = 0.1;                   ///< seconds per step
  double vehicle_rate_min = 0.06;    ///< arrivals per second per entry lane, drawn per run in [min, max]
  double vehicle_rate_max = 0.30;
  double walker_rate_min = 0.02;     ///< pedestrian/cyclist arrivals per second per kerb, drawn per run
  double walker_rate_max = 0.08;
  double cyclist_fraction = 0.3;     ///< share of walkers that are cyclists
  double lookahead = 80.0;           ///< metres a driver looks ahead along its route
  double safety_margin = 0.15;       ///< metres added to the collision threshold by the safety check
  double stuck_removal_s = 60.0;     ///< a vehicle standing this long is removed (deadlock breaker)
};

/// The recorded life of one agent: contiguous states from `first_step` on, one per step.
struct Track {
  std::int64_t serial = 0;  ///< order of appearance in the run, from 0
  AgentType type = AgentType::Car;
  Index first_step = 0;
  std::vector<AgentState> states;

  Index end_step() const { return first_step + static_cast<Index>(states.size()); }
};

/// Counters of one run (for tests and docs).
struct SimulationStats {
  Index vehicles_spawned = 0;
  Index walkers_spawned = 0;
  Index safety_stops = 0;      ///< moves refused by the safety check
  Index stuck_removed = 0;     ///< vehicles removed by the deadlock breaker
  Index lane_changes = 0;
  Index yields = 0;            ///< vehicle-steps spent braking for a conflict zone or crosswalk
};

/// Metres before a conflict core where a yielding vehicle's front stops (beyond the driver's min gap).
inline constexpr double kStopClearance = 1.5;

class TrafficSimulation {
public:
  /// `net` must outlive the simulation.
  TrafficSimulation(const RoadNetwork& net, std::uint64_t seed, SimulationConfig config = {})
      : net_(net), cfg_(config), rng_(seed) {
    for (std::size_t i = 0; i < net_.sources.size(); ++i) {
      rates_.push_back(rng_.uniform(cfg_.vehicle_rate_min, cfg_.vehicle_rate_max));
      next_arrival_.push_back(rng_.exponential(rates_.back()));
    }
    for (std::size_t w = 0; w < 2 * net_.walks.size(); ++w) {
      walker_rates_.push_back(rng_.uniform(cfg_.walker_rate_min, cfg_.walker_rate_max));
      next_walker_.push_back(rng_.exponential(walker_rates_.back()));
    }
    occupants_.resize(net_.lanes.size());
    on_lane_.resize(net_.lanes.size());
  }

  /// Advances one step: spawns, decides, moves, checks, records. Every live agent gets one state per step.
  void step() {
    const double t = static_cast<double>(step_) * cfg_.dt;
    build_occupancy();
    for (std::size_t i = 0; i < vehicles_.size(); ++i) vehicles_[i].accel = acceleration(i);
    if (step_ % 5 == 0)
      for (std::size_t i = 0; i < vehicles_.size(); ++i) consider_lane_change(i);
    move_vehicles();
    move_walkers();
    spawn_vehicles(t);
    spawn_walkers(t);
    record();
    ++step_;
  }

  Index steps() const { return step_; }
  const std::vector<Track>& tracks() const { return tracks_; }
  const SimulationStats& stats() const { return stats_; }
  const RoadNetwork& network() const { return net_; }

private:
  struct Vehicle {
    Index track = 0;
    DriverParams p;
    Index route = 0, k = 0;  // route and position of the current lane in it
    double s = 0;            // arc length of the centre on the current lane
    double v = 0;            // speed along the path
    double d = 0;            // lateral offset (lane change)
    double lc_d0 = 0, lc_sigma = 0, lc_distance = 0;  // lane change: start offset, progress, total distance
    Index lc_from = -1;      // lane being left, -1 when not changing lanes
    double lc_from_s = 0;    // arc length of the centre projected on lc_from
    Index hint = 0;
    double accel = 0;
    double stopped = 0;      // seconds standing
    BoxPose pose;
    bool leaving = false;
  };
  struct Walker {
    Index track = 0;
    Index walk = 0;
    bool forward = true;   // from kerb a to kerb b
    double speed = 1.3;
    double u = 0;          // distance along the walking line from the start kerb (negative: approaching)
    double x = 0, y = 0;
    bool crossing = false;
  };
  struct Occupant {
    Index vehicle;
    double s;
  };

  // ---- geometry helpers
  double lane_length(Index lane) const { return net_.lanes[lane].path.length(); }
  const Route& route_of(const Vehicle& a) const { return net_.routes[static_cast<std::size_t>(a.route)]; }
  Index lane_of(const Vehicle& a) const { return route_of(a).lanes[static_cast<std::size_t>(a.k)]; }
  double route_s(const Vehicle& a) const { return route_of(a).offsets[static_cast<std::size_t>(a.k)] + a.s; }

  double lane_change_slope(const Vehicle& a) const {
    if (a.lc_from < 0) return 0.0;
    return -a.lc_d0 * std::numbers::pi / (2 * a.lc_distance) * std::sin(std::numbers::pi * a.lc_sigma / a.lc_distance);
  }

  BoxPose pose_of(Vehicle& a) const {
    BoxPose b;
    double h;
    net_.lanes[lane_of(a)].path.pose(a.s, a.d, a.hint, b.x, b.y, h);
    b.yaw = wrap_angle(h + std::atan(lane_change_slope(a)));
    b.length = a.p.length;
    b.width = a.p.width;
    return b;
  }

  double desired_speed(const Vehicle& a) const {
    const Route& r = route_of(a);
    double v0 = a.p.speed_factor * net_.lanes[lane_of(a)].speed_limit;
    const double S = route_s(a);
    for (auto m = static_cast<std::size_t>(a.k) + 1; m < r.lanes.size(); ++m) {
      const double dist = r.offsets[m] - S - a.p.length / 2;
      if (dist > 80.0) break;
      const double lim = a.p.speed_factor * net_.lanes[r.lanes[m]].speed_limit;
      v0 = std::min(v0, std::sqrt(lim * lim + 2 * a.p.comfort_decel * std::max(0.0, dist)));
    }
    return v0;
  }

  // ---- occupancy: who is where along each lane (real positions plus projections used for car following)
  void add_occupant(Index lane, Index vehicle, double s) { occupants_[lane].push_back({vehicle, s}); }

  void build_occupancy() {
    for (auto& o : occupants_) o.clear();
    for (auto& o : on_lane_) o.clear();
    for (std::size_t i = 0; i < vehicles_.size(); ++i) {
      Vehicle& a = vehicles_[i];
      const auto vi = static_cast<Index>(i);
      const Index lane = lane_of(a);
      add_occupant(lane, vi, a.s);
      on_lane_[lane].push_back({vi, a.s});
      const Route& r = route_of(a);
      if (a.k > 0 && a.s - a.p.length / 2 < 0) {
        const Index prev = r.lanes[static_cast<std::size_t>(a.k) - 1];
        add_occupant(prev, vi, lane_length(prev) + a.s);
        on_lane_[prev].push_back({vi, lane_length(prev) + a.s});
      }
      if (a.lc_from >= 0) {
        a.lc_from_s = net_.lanes[a.lc_from].path.project(a.pose.x, a.pose.y).s;
        add_occupant(a.lc_from, vi, a.lc_from_s);
      }
      for (const Conflict& c : net_.conflicts[lane]) {
        const double len_b = lane_length(lane), len_a = lane_length(c.other);
        if (c.kind == ConflictKind::Merge) {
          // Vehicles that may still yield (lower rank, before their stop point) are not projected, or the
          // priority traffic would queue behind a vehicle that waits for it.
          const bool near = a.s + a.p.length / 2 >= c.from - 30.0;
          const bool committed = a.s + a.p.length / 2 > c.core_from - kStopClearance;
          if (near && (committed || net_.lanes[lane].priority() >= net_.lanes[c.other].priority()))
            add_occupant(c.other, vi, len_a - (len_b - a.s));
        } else if (c.kind == ConflictKind::Diverge) {
          if (a.s - a.p.length / 2 < c.to) add_occupant(c.other, vi, a.s);
        }
      }
    }
  }

  /// Nearest vehicle ahead along route `route` from lane position k, arc length s (centre), within the
  /// lookahead; writes the bumper gap and its speed. Returns -1 if none.
  Index leader(Index self, Index route, Index k, double s, double length, double& gap, double& speed) const {
    const Route& r = net_.routes[static_cast<std::size_t>(route)];
    const double S = r.offsets[static_cast<std::size_t>(k)] + s;
    Index best = -1;
    double best_rel = std::numeric_limits<double>::infinity();
    for (auto m = static_cast<std::size_t>(k); m < r.lanes.size(); ++m) {
      if (r.offsets[m] - S > cfg_.lookahead) break;
      for (const Occupant& o : occupants_[r.lanes[m]]) {
        if (o.vehicle == self) continue;
        const double rel = r.offsets[m] + o.s - S;
        if (rel > 0 && rel < best_rel) {
          best_rel = rel;
          best = o.vehicle;
        }
      }
      if (best >= 0) break;
    }
    if (best < 0) return -1;
    const Vehicle& b = vehicles_[static_cast<std::size_t>(best)];
    gap = best_rel - (length + b.p.length) / 2;
    speed = b.v;
    return best;
  }

  /// Nearest vehicle behind on `lane` (and its predecessor on `route` if the lane starts close behind).
  Index follower(Index self, Index route, Index k, double s, double length, double& gap) const {
    const Route& r = net_.routes[static_cast<std::size_t>(route)];
    Index best = -1;
    double best_rel = std::numeric_limits<double>::infinity();
    for (Index m = k; m >= 0 && m >= k - 1; --m) {
      const double base = r.offsets[static_cast<std::size_t>(m)] - r.offsets[static_cast<std::size_t>(k)];
      for (const Occupant& o : occupants_[r.lanes[static_cast<std::size_t>(m)]]) {
        if (o.vehicle == self) continue;
        const double rel = s - (base + o.s);
        if (rel >= 0 && rel < best_rel) {
          best_rel = rel;
          best = o.vehicle;
        }
      }
    }
    if (best < 0) return -1;
    gap = best_rel - (length + vehicles_[static_cast<std::size_t>(best)].p.length) / 2;
    return best;
  }

  /// Seconds to drive `dist` metres from speed v accelerating at `accel` up to `vmax`.
  static double travel_time(double dist, double v, double accel, double vmax) {
    if (dist <= 0) return 0.0;
    vmax = std::max(vmax, 0.5);
    const double t_acc = std::max(0.0, (vmax - v) / accel);
    const double d_acc = v * t_acc + 0.5 * accel * t_acc * t_acc;
    if (d_acc >= dist) return (-v + std::sqrt(v * v + 2 * accel * dist)) / accel;
    return t_acc + (dist - d_acc) / vmax;
  }

  /// Why a vehicle waits before a conflict zone.
  enum class Wait { No, Priority, Occupied };

  /// Whether vehicle `a` must wait before conflict `c` of `lane`, whose core spans [z0, z1] along its route.
  /// Vehicles heading for the other lane (on it or up to two lanes before it) are checked: one occupying the
  /// core of a crossing blocks whatever its rank (Occupied); one with priority blocks if it reaches the core
  /// before `a` has cleared it plus the driver's critical gap (Priority). Equal ranks: first to arrive goes.
  Wait must_yield(const Vehicle& a, Index self, Index lane, const Conflict& c, double z0, double z1) const {
    const double S = route_s(a);
    const double front = S + a.p.length / 2;
    const double v0 = desired_speed(a);
    const double t_in_i = travel_time(z0 - front, a.v, a.p.max_accel, v0);
    // A crossing is clear when the rear has left the core; a merge when the front reaches the merge point.
    const double clear_dist = c.kind == ConflictKind::Merge ? z1 - front : z1 - S + a.p.length / 2 + 1.0;
    const double t_clear_i = travel_time(clear_dist, a.v, a.p.max_accel, v0);
    const int prio_i = net_.lanes[lane].priority();
    const int prio_b = net_.lanes[c.other].priority();
    Wait wait = Wait::No;
    auto check = [&](Index feeder) {
      for (const Occupant& o : on_lane_[feeder]) {
        if (o.vehicle == self) continue;
        const Vehicle& b = vehicles_[static_cast<std::size_t>(o.vehicle)];
        const Route& rb = route_of(b);
        const Index kb = rb.find(c.other, std::max<Index>(0, b.k - 1));
        if (kb < 0) continue;
        const double Sb = route_s(b);
        const double zb0 = rb.offsets[static_cast<std::size_t>(kb)] + c.other_core_from;
        const double zb1 = rb.offsets[static_cast<std::size_t>(kb)] + c.other_core_to;
        if (Sb - b.p.length / 2 > zb1 + 1.0) continue;  // cleared
        const double dist_b = zb0 - (Sb + b.p.length / 2);
        if (dist_b > cfg_.lookahead) continue;
        const bool in_core = dist_b < 1.0;
        if (in_core && c.kind == ConflictKind::Cross) {
          wait = Wait::Occupied;  // whatever the rank
          return;
        }
        bool priority = prio_b > prio_i;
        if (prio_b == prio_i) {
          const double t_in_b = dist_b / std::max(b.v, 0.5);
          priority = t_in_b < t_in_i || (t_in_b == t_in_i && o.vehicle < self);
        }
        if (priority && (in_core || dist_b / std::max(b.v, 1.0) < t_clear_i + a.p.critical_gap)) wait = Wait::Priority;
      }
    };
    check(c.other);
    for (auto p1 : net_.map.lanes[static_cast<std::size_t>(c.other)].predecessors) {
      const Index l1 = *net_.map.index_of(p1);
      check(l1);
      for (auto p2 : net_.map.lanes[static_cast<std::size_t>(l1)].predecessors) check(*net_.map.index_of(p2));
    }
    return wait;
  }

  /// Whether a walker on the crossing has not yet passed the lane of this zone (by half a lane plus 1 m).
  bool walk_blocked(const CrosswalkZone& z) const {
    const double len = walk_length(z.walk);
    for (const Walker& w : walkers_) {
      if (w.walk != z.walk || !w.crossing) continue;
      const double lane_at = w.forward ? z.walk_at : len - z.walk_at;
      if (w.u < lane_at + 2.75) return true;
    }
    return false;
  }

  double acceleration(std::size_t i) {
    Vehicle& a = vehicles_[i];
    const auto self = static_cast<Index>(i);
    const Route& r = route_of(a);
    const double v0 = desired_speed(a);
    double gap, lead_v;
    double acc = leader(self, a.route, a.k, a.s, a.p.length, gap, lead_v) >= 0
                     ? idm_acceleration(a.p, a.v, v0, gap, lead_v)
                     : idm_acceleration(a.p, a.v, v0, std::numeric_limits<double>::infinity(), 0.0);
    if (a.lc_from >= 0) {  // still partly in the lane being left: keep behind its traffic too
      double best = std::numeric_limits<double>::infinity();
      Index ahead = -1;
      for (const Occupant& o : occupants_[a.lc_from])
        if (o.vehicle != self && o.s > a.lc_from_s && o.s < best) {
          best = o.s;
          ahead = o.vehicle;
        }
      if (ahead >= 0) {
        const Vehicle& b = vehicles_[static_cast<std::size_t>(ahead)];
        acc = std::min(acc, idm_acceleration(a.p, a.v, v0, best - a.lc_from_s - (a.p.length + b.p.length) / 2, b.v));
      }
    }
    const double S = route_s(a);
    const double front = S + a.p.length / 2;
    auto stop_at = [&](double z) {
      acc = std::min(acc, idm_acceleration(a.p, a.v, v0, z - front - 0.5, 0.0));
    };
    if (r.dead_end) stop_at(r.length);
    bool yielding = false;
    for (auto m = static_cast<std::size_t>(a.k); m < r.lanes.size(); ++m) {
      if (r.offsets[m] - S > cfg_.lookahead) break;
      const Index lane = r.lanes[m];
      for (const Conflict& c : net_.conflicts[lane]) {
        if (c.kind == ConflictKind::Diverge) continue;
        const double z0 = r.offsets[m] + c.core_from, z1 = r.offsets[m] + c.core_to;
        if (front > z0 || z0 - front > cfg_.lookahead) continue;  // in the core, or far
        // Past the stop point a driver is committed to go before priority traffic, but still stops short of a
        // crossing core that another vehicle occupies.
        const bool before_stop = front <= z0 - kStopClearance;
        const double stop = before_stop ? z0 - kStopClearance : z0;
        const Wait wait = must_yield(a, self, lane, c, z0, z1);
        if (wait == Wait::No) continue;
        const double needed = a.v * a.v / (2 * std::max(stop - front - 0.5, 0.05));
        if (wait == Wait::Priority && (!before_stop || needed > 0.75 * kMaxBraking)) continue;  // committed: go
        stop_at(stop);
        yielding = true;
      }
      for (const CrosswalkZone& z : net_.crosswalk_zones[lane]) {
        const double z0 = r.offsets[m] + z.from;
        if (front > z0 || z0 - front > cfg_.lookahead) continue;
        if (!walk_blocked(z)) continue;
        stop_at(z0);
        yielding = true;
      }
    }
    if (yielding) ++stats_.yields;
    return acc;
  }

  // ---- lane changes
  void consider_lane_change(std::size_t i) {
    Vehicle& a = vehicles_[i];
    if (a.lc_from >= 0 || a.leaving) return;
    const auto self = static_cast<Index>(i);
    const Index lane = lane_of(a);
    const Lane& L = net_.map.lanes[static_cast<std::size_t>(lane)];
    const Route& r = route_of(a);
    const double to_end = r.length - route_s(a);
    for (int side = 0; side < 2; ++side) {
      const bool allowed = side == 0 ? L.can_change_left : L.can_change_right;
      const auto& nb = side == 0 ? L.left_neighbor : L.right_neighbor;
      if (!allowed || !nb) continue;
      const Index target = *net_.map.index_of(*nb);
      if (net_.routes_through[target].empty()) continue;
      const Index tr = net_.routes_through[target].front();
      const Route& rt = net_.routes[static_cast<std::size_t>(tr)];
      if (rt.dead_end && !r.dead_end) continue;
      const Index tk = rt.find(target);
      const PathProjection pr = net_.lanes[target].path.project(a.pose.x, a.pose.y);
      if (pr.s < a.p.length || pr.s > lane_length(target) - 1.0) continue;
      double gap_front = std::numeric_limits<double>::infinity(), lead_v = 0, gap_back = 0;
      leader(self, tr, tk, pr.s, a.p.length, gap_front, lead_v);
      const Index f = follower(self, tr, tk, pr.s, a.p.length, gap_back);
      const double v0 = desired_speed(a);
      const double a_new = idm_acceleration(a.p, a.v, v0, gap_front, lead_v);
      // A driver waiting at the end of an on-ramp accepts a new follower braking harder and a shorter gap.
      const bool forcing = r.dead_end && a.stopped > 5.0;
      const double b_safe = forcing ? 5.0 : 3.0;
      if (gap_front < 2.0 || a_new < -b_safe) continue;
      double follower_gain = 0;
      if (f >= 0) {
        const Vehicle& b = vehicles_[static_cast<std::size_t>(f)];
        if (gap_back < (forcing ? 1.0 + 0.3 * b.v : 2.0 + 0.5 * b.v)) continue;
        const double b_new = idm_acceleration(b.p, b.v, desired_speed(b), gap_back, a.v);
        if (b_new < -b_safe) continue;
        follower_gain = b_new - b.accel;
      }
      double incentive = a_new - a.accel + a.p.politeness * follower_gain;
      if (r.dead_end && to_end < 200.0) incentive += 10.0;  // on-ramp: must merge
      if (incentive <= a.p.lane_change_threshold) continue;
      a.route = tr;
      a.k = tk;
      a.s = pr.s;
      a.d = pr.d;
      a.hint = 0;
      a.lc_from = lane;
      a.lc_d0 = pr.d;
      a.lc_sigma = 0;
      a.lc_distance = std::max(20.0, a.v * a.p.lane_change_duration);
      ++stats_.lane_changes;
      return;
    }
  }

  // ---- motion
  bool vehicle_conflicts(std::size_t i, const BoxPose& p) const {
    for (std::size_t j = 0; j < vehicles_.size(); ++j)
      if (j != i && boxes_conflict(p, vehicles_[j].pose, cfg_.safety_margin)) return true;
    for (const Walker& w : walkers_)
      if (walker_conflict(p, w.x, w.y)) return true;
    return false;
  }

  void move_vehicles() {
    // In order: vehicle i checks its new pose against the new poses of 0..i-1 and the old poses of i+1..,
    // because `pose` is overwritten in place. Standing still is always safe (see file comment).
    for (std::size_t i = 0; i < vehicles_.size(); ++i) {
      Vehicle& a = vehicles_[i];
      const Vehicle saved = a;
      a.v = std::max(0.0, a.v + a.accel * cfg_.dt);
      const double ds = a.v * cfg_.dt;
      a.s += ds;
      if (a.lc_from >= 0) {
        a.lc_sigma += ds;
        if (a.lc_sigma >= a.lc_distance) {
          a.lc_from = -1;
          a.d = 0;
        } else {
          a.d = a.lc_d0 * 0.5 * (1 + std::cos(std::numbers::pi * a.lc_sigma / a.lc_distance));
        }
      }
      const Route& r = route_of(a);
      while (a.k + 1 < static_cast<Index>(r.lanes.size()) && a.s > lane_length(lane_of(a))) {
        a.s -= lane_length(lane_of(a));
        ++a.k;
        a.hint = 0;
      }
      a.leaving = a.k + 1 == static_cast<Index>(r.lanes.size()) && a.s > lane_length(lane_of(a)) + a.p.length / 2;
      const BoxPose p = pose_of(a);
      if (!a.leaving && vehicle_conflicts(i, p)) {
        const BoxPose old = saved.pose;
        a = saved;
        a.v = 0;
        a.pose = old;
        ++stats_.safety_stops;
      } else {
        a.pose = p;
      }
      a.stopped = a.v < 0.1 ? a.stopped + cfg_.dt : 0.0;
    }
    std::size_t w = 0;
    for (std::size_t i = 0; i < vehicles_.size(); ++i) {
      const bool stuck = vehicles_[i].stopped > cfg_.stuck_removal_s;
      if (stuck) ++stats_.stuck_removed;
      if (!vehicles_[i].leaving && !stuck) vehicles_[w++] = vehicles_[i];
    }
    vehicles_.resize(w);
  }

  void walker_position(const Walker& w, double u, double& x, double& y) const {
    const WalkLine& line = net_.walks[static_cast<std::size_t>(w.walk)];
    const Vec2 from = w.forward ? line.a : line.b, to = w.forward ? line.b : line.a;
    const double len = std::hypot(to.x - from.x, to.y - from.y);
    x = from.x + (to.x - from.x) * u / len;
    y = from.y + (to.y - from.y) * u / len;
  }

  double walk_length(Index walk) const {
    const WalkLine& l = net_.walks[static_cast<std::size_t>(walk)];
    return std::hypot(l.b.x - l.a.x, l.b.y - l.a.y);
  }

  /// A walker may step onto the road if no vehicle is on the crossing and every approaching one can stop
  /// before it braking at most 2.5 m/s^2.
  bool crossing_clear(Index walk) const {
    for (const Vehicle& a : vehicles_) {
      const Route& r = route_of(a);
      const double S = route_s(a);
      for (auto m = static_cast<std::size_t>(std::max<Index>(0, a.k - 1)); m < r.lanes.size(); ++m) {
        for (const CrosswalkZone& z : net_.crosswalk_zones[r.lanes[m]]) {
          if (z.walk != walk) continue;
          const double z0 = r.offsets[m] + z.from, z1 = r.offsets[m] + z.to;
          const double front = S + a.p.length / 2, rear = S - a.p.length / 2;
          if (rear > z1) continue;
          if (front > z0 - 0.5) return false;
          if (a.v * a.v / (2 * (z0 - 0.5 - front)) > 2.5) return false;
        }
      }
    }
    return true;
  }

  void move_walkers() {
    for (Walker& w : walkers_) {
      const double len = walk_length(w.walk);
      double u = w.u;
      if (!w.crossing && w.u >= 0 && w.u < len) {
        if (!crossing_clear(w.walk)) continue;  // wait at the kerb
        w.crossing = true;
      }
      u = w.u + w.speed * cfg_.dt;
      if (w.crossing && u >= len) w.crossing = false;
      if (w.u < 0 && u > 0) u = 0;  // reach the kerb, then decide
      double x, y;
      walker_position(w, u, x, y);
      bool blocked = false;
      for (const Vehicle& a : vehicles_)
        if (walker_conflict(a.pose, x, y)) blocked = true;
      if (blocked) {
        ++stats_.safety_stops;
        continue;
      }
      w.u = u;
      w.x = x;
      w.y = y;
    }
    std::size_t k = 0;
    for (std::size_t i = 0; i < walkers_.size(); ++i)
      if (walkers_[i].u < walk_length(walkers_[i].walk) + 3.0) walkers_[k++] = walkers_[i];
    walkers_.resize(k);
  }

  // ---- spawning and recording
  Index new_track(AgentType type) {
    Track t;
    t.serial = static_cast<std::int64_t>(tracks_.size());
    t.type = type;
    t.first_step = step_;
    tracks_.push_back(std::move(t));
    return static_cast<Index>(tracks_.size()) - 1;
  }

  void spawn_vehicles(double t) {
    bool occupancy_current = false;
    for (std::size_t e = 0; e < net_.sources.size(); ++e) {
      if (next_arrival_[e] > t) continue;
      if (!occupancy_current) build_occupancy();
      occupancy_current = true;
      Vehicle a;
      a.p = sample_driver(rng_, net_.lanes[net_.sources[e]].speed_limit > 16.0);
      const auto& options = net_.routes_from[e];
      a.route = options[static_cast<std::size_t>(rng_.below(static_cast<Index>(options.size())))];
      a.k = 0;
      a.s = a.p.length / 2;
      double gap = std::numeric_limits<double>::infinity(), lead_v = 0;
      const bool has_leader = leader(-1, a.route, 0, a.s, a.p.length, gap, lead_v) >= 0;
      const double v0 = desired_speed(a);
      a.v = v0;
      if (has_leader) {
        while (a.v > 0 && idm_acceleration(a.p, a.v, v0, gap, lead_v) < -a.p.comfort_decel) a.v -= 1.0;
        a.v = std::max(0.0, a.v);
      }
      a.pose = pose_of(a);
      if ((has_leader && gap < a.p.min_gap) || vehicle_conflicts(vehicles_.size(), a.pose)) {
        if (t - next_arrival_[e] > 20.0) next_arrival_[e] = t + rng_.exponential(rates_[e]);  // give up
        continue;  // entry blocked: try again next step
      }
      a.track = new_track(AgentType::Car);
      vehicles_.push_back(a);
      ++stats_.vehicles_spawned;
      next_arrival_[e] = t + std::max(1.0, rng_.exponential(rates_[e]));
    }
  }

  void spawn_walkers(double t) {
    for (std::size_t e = 0; e < next_walker_.size(); ++e) {
      if (next_walker_[e] > t) continue;
      next_walker_[e] = t + std::max(2.0, rng_.exponential(walker_rates_[e]));
      Walker w;
      w.walk = static_cast<Index>(e / 2);
      w.forward = e % 2 == 0;
      const bool cyclist = rng_.bernoulli(cfg_.cyclist_fraction);
      w.speed = cyclist ? rng_.uniform(2.5, 4.5) : rng_.uniform(1.0, 1.7);
      w.u = -rng_.uniform(2.0, 6.0);
      walker_position(w, w.u, w.x, w.y);
      bool blocked = false;
      for (const Walker& o : walkers_)
        if (std::hypot(o.x - w.x, o.y - w.y) < 1.0) blocked = true;
      if (blocked) continue;
      w.track = new_track(AgentType::PedestrianOrBicycle);
      walkers_.push_back(w);
      ++stats_.walkers_spawned;
    }
  }

  void record() {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (const Vehicle& a : vehicles_) {
      Track& tr = tracks_[static_cast<std::size_t>(a.track)];
      AgentState st;
      st.x = a.pose.x;
      st.y = a.pose.y;
      if (tr.states.empty()) {
        st.vx = a.v * std::cos(a.pose.yaw);
        st.vy = a.v * std::sin(a.pose.yaw);
      } else {
        st.vx = (a.pose.x - tr.states.back().x) / cfg_.dt;
        st.vy = (a.pose.y - tr.states.back().y) / cfg_.dt;
      }
      st.yaw = a.pose.yaw;
      st.length = a.p.length;
      st.width = a.p.width;
      tr.states.push_back(st);
    }
    for (const Walker& w : walkers_) {
      Track& tr = tracks_[static_cast<std::size_t>(w.track)];
      AgentState st;
      st.x = w.x;
      st.y = w.y;
      if (!tr.states.empty()) {
        st.vx = (w.x - tr.states.back().x) / cfg_.dt;
        st.vy = (w.y - tr.states.back().y) / cfg_.dt;
      }
      st.yaw = nan;
      st.length = nan;
      st.width = nan;
      tr.states.push_back(st);
    }
  }

  const RoadNetwork& net_;
  SimulationConfig cfg_;
  Rng rng_;
  Index step_ = 0;
  std::vector<double> rates_, next_arrival_, walker_rates_, next_walker_;
  std::vector<Vehicle> vehicles_;
  std::vector<Walker> walkers_;
  std::vector<Track> tracks_;
  std::vector<std::vector<Occupant>> occupants_, on_lane_;
  SimulationStats stats_;
};

}  // namespace dyngraph::forecast::synthetic
