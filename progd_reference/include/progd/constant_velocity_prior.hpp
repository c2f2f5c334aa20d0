#pragma once
/// \file
/// The constant-velocity extrapolation ProgD's heads predict offsets from (Config::decoder.
/// constant_velocity_offsets; docs/progd.md "Deviations"). A target continues its velocity at its last valid
/// observed step: at future step t (1-based) it is displaced from its present position c_i0 by
///
///     D_i(t) = v_i dt (t + g_i),   g_i = steps between that last valid step and the present (0 for most),
///
/// the rule of forecast::ConstantVelocityPredictor, in the scene frame (v_i: history columns vx, vy, m/s).
/// A head that predicts the positions of steps s_1..s_m of an interval starting at step `from` (0 for the
/// present) adds D_i(s_j) - D_i(from) to its offsets, so zero head outputs give the constant-velocity forecast
/// along the whole differentiable chain c_i,p = c_i,p-1 + offsets. Plain values (no gradient); metres.

#include <cmath>
#include <span>
#include <vector>

#include "progd/explicit_instantiation.hpp"
#include "progd/scene_batch.hpp"

namespace progd {

/// n x 2 T_f: row i = D_i(1), ..., D_i(T_f) (x, y per step) of target i of `b` for `dt` seconds per step. A
/// target without any valid observed step, or whose velocity is not finite, gets zeros: non-finite inputs then
/// reach the training loop's NaN guard through the gradient instead of breaking the decoder's graphs.
template <class Scalar>
RowMatrix<Scalar> constant_velocity_displacements(const SceneBatch<Scalar>& b, double dt) {
  const Index T = b.observed_steps, Tf = b.future_steps, n = b.num_targets();
  RowMatrix<Scalar> out = RowMatrix<Scalar>::Zero(n, 2 * Tf);
  for (Index i = 0; i < n; ++i) {
    const Index agent = b.targets[static_cast<std::size_t>(i)];
    Index last = T - 1;
    while (last >= 0 && b.history_padding(agent, last)) --last;
    if (last < 0) continue;
    const double vx = double(b.history(agent * T + last, 2)), vy = double(b.history(agent * T + last, 3));
    if (!std::isfinite(vx) || !std::isfinite(vy)) continue;
    const auto lead = static_cast<double>(T - 1 - last);
    for (Index t = 0; t < Tf; ++t) {
      const double elapsed = dt * (static_cast<double>(t + 1) + lead);
      out(i, 2 * t) = static_cast<Scalar>(vx * elapsed);
      out(i, 2 * t + 1) = static_cast<Scalar>(vy * elapsed);
    }
  }
  return out;
}

/// R x 2 m: row r = D_s(steps[j]) - D_s(from) for j = 0..m-1, s = source[r] (steps are 1-based future steps,
/// from = 0 is the present where D = 0). `displacements` is constant_velocity_displacements' n x 2 T_f.
template <class Scalar>
RowMatrix<Scalar> displacement_since(const RowMatrix<Scalar>& displacements, std::span<const Index> source, Index from,
                                     std::span<const Index> steps) {
  const auto R = static_cast<Index>(source.size()), m = static_cast<Index>(steps.size());
  RowMatrix<Scalar> out(R, 2 * m);
  for (Index r = 0; r < R; ++r) {
    const Index s = source[static_cast<std::size_t>(r)];
    const Scalar x0 = from > 0 ? displacements(s, 2 * from - 2) : Scalar(0);
    const Scalar y0 = from > 0 ? displacements(s, 2 * from - 1) : Scalar(0);
    for (Index j = 0; j < m; ++j) {
      const Index t = steps[static_cast<std::size_t>(j)];
      out(r, 2 * j) = displacements(s, 2 * t - 2) - x0;
      out(r, 2 * j + 1) = displacements(s, 2 * t - 1) - y0;
    }
  }
  return out;
}

// The float instantiations of this header: extern with PROGD_COMPILED, defined once in the
// dyngraph::progd_compiled library (see progd/explicit_instantiation.hpp).
#define PROGD_INSTANTIATIONS_CONSTANT_VELOCITY_PRIOR(PREFIX, Scalar) \
  PREFIX template RowMatrix<Scalar> constant_velocity_displacements<Scalar>(const SceneBatch<Scalar>&, double); \
  PREFIX template RowMatrix<Scalar> displacement_since<Scalar>(const RowMatrix<Scalar>&, std::span<const Index>, Index, std::span<const Index>);
PROGD_EXTERN_FLOAT(PROGD_INSTANTIATIONS_CONSTANT_VELOCITY_PRIOR)

}  // namespace progd
