#pragma once
/// \file
/// ProgD's training objective (paper Sec. 3.4, docs: progd-model.md "Training") over a batch laid out by
/// dyngraph::ModeReplication (K modes of B scenarios; the replicated agents are the interesting agents I):
///
///     L = L_joint + lambda1 L_mid + lambda2 L_marg + lambda3 L_cls.
///
/// Mode selection (plain values, no gradient):
///  - k*_b = argmin_k sum_i ||joint_k(i, T_f) - gt(i, T_f)||_2 over the agents of scenario b with ground truth
///    at T_f. If none has, each agent with some ground truth uses its last valid step instead of T_f.
///  - The marginal mode of agent i: argmin_k of the same L2 error of its marginal prediction, at T_f when it has
///    ground truth there, else at its last valid step.
///  - First k on ties. An agent with no valid future step is left out of every term; a scenario none of whose
///    agents has one is left out of L_cls and gets best_mode -1.
/// Terms: smooth L1 (beta 1, torch semantics) of the chosen rows against the ground truth, summed over the valid
/// (agent, step, coordinate) entries and divided by their number (0 when there are none), so every term is a
/// mean over the batch, not over scenarios. L_mid compares the coarse points of interval p (future steps
/// tau p + 1 .. tau (p + 1), 1-based) with the ground truth at its midpoint step tau p + max(tau / 2, 1)
/// (integer division: for tau = 1 the midpoint is the step itself) and at its last step tau (p + 1), using mode
/// k*_b. L_cls is the mean over scenarios of the cross-entropy of their logits against k*_b.
/// Only the chosen rows are gathered, so the other modes receive no gradient. Ground-truth entries at invalid
/// steps are never read (they may be NaN).

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "dyngraph/autodiff/elementwise.hpp"
#include "dyngraph/autodiff/loss.hpp"
#include "dyngraph/autodiff/mask.hpp"
#include "dyngraph/autodiff/reduce.hpp"
#include "dyngraph/autodiff/segment.hpp"
#include "dyngraph/core/mode_replication.hpp"
#include "progd/explicit_instantiation.hpp"

namespace progd {

namespace ad = dyngraph::ad;

/// Ground truth of the interesting agents, one row per un-replicated agent row (ModeReplication::offsets order).
template <class Scalar>
struct LossTargets {
  /// n x (2 T_f): row i = x_1, y_1, ..., x_Tf, y_Tf, scene frame, metres. Entries at invalid steps are ignored.
  dyngraph::RowMatrix<Scalar> future;
  /// n x T_f, true = ground truth present at that step.
  ad::Mask valid;
};

/// Weights of the auxiliary terms (the paper's lambda1 = lambda2 = 1; lambda3 is a setting).
struct LossWeights {
  double mid = 1.0;             ///< lambda1, coarse points
  double marginal = 1.0;        ///< lambda2, marginal predictions
  double classification = 1.0;  ///< lambda3, mode logits
};

/// Every term as a 1 x 1 tape variable, and the selected joint mode of each scenario.
template <class Scalar>
struct LossTerms {
  ad::Var<Scalar> total, joint, mid, marginal, classification;
  std::vector<dyngraph::Index> best_mode;  ///< k*_b per scenario (B entries); -1 when it has no ground truth
};

namespace detail {

using Index = dyngraph::Index;

/// The 0-based future step whose position selects an agent's best mode: T_f - 1 when it has ground truth there,
/// else its last valid step; -1 when it has none.
inline Index selection_step(const ad::Mask& valid, Index agent) {
  for (Index t = valid.cols() - 1; t >= 0; --t)
    if (valid(agent, t)) return t;
  return -1;
}

/// ||prediction(row, step) - future(agent, step)||_2 in metres (rows hold x, y per step).
template <class Scalar>
double displacement(const dyngraph::RowMatrix<Scalar>& prediction, Index row,
                    const dyngraph::RowMatrix<Scalar>& future, Index agent, Index step) {
  const double dx = double(prediction(row, 2 * step)) - double(future(agent, 2 * step));
  const double dy = double(prediction(row, 2 * step + 1)) - double(future(agent, 2 * step + 1));
  return std::hypot(dx, dy);
}

/// argmin over k of cost(k), first k on ties.
template <class Cost>
Index argmin_mode(Index num_modes, Cost cost) {
  Index best = 0;
  double best_cost = std::numeric_limits<double>::infinity();
  for (Index k = 0; k < num_modes; ++k) {
    const double c = cost(k);
    if (c < best_cost) {
      best = k;
      best_cost = c;
    }
  }
  return best;
}

/// Ground truth of `agents` at `steps` (0-based), laid out like a prediction row: x, y per listed step.
template <class Scalar>
struct StepTargets {
  dyngraph::RowMatrix<Scalar> position;  ///< agents x (2 steps); 0 where missing
  ad::Mask missing;                      ///< agents x (2 steps), true = no ground truth (masked out)
  Index num_valid = 0;                   ///< entries with ground truth
};

template <class Scalar>
StepTargets<Scalar> targets_at_steps(const LossTargets<Scalar>& targets, const std::vector<Index>& agents,
                                     const std::vector<Index>& steps) {
  const auto n = static_cast<Index>(agents.size()), m = static_cast<Index>(steps.size());
  StepTargets<Scalar> out{dyngraph::RowMatrix<Scalar>::Zero(n, 2 * m), ad::Mask::Constant(n, 2 * m, true), 0};
  for (Index r = 0; r < n; ++r) {
    const Index agent = agents[static_cast<std::size_t>(r)];
    for (Index j = 0; j < m; ++j) {
      const Index step = steps[static_cast<std::size_t>(j)];
      if (!targets.valid(agent, step)) continue;
      for (Index c = 0; c < 2; ++c) {
        out.position(r, 2 * j + c) = targets.future(agent, 2 * step + c);
        out.missing(r, 2 * j + c) = false;
      }
      out.num_valid += 2;
    }
  }
  return out;
}

/// Sum of smooth L1 (beta 1) over the entries with ground truth, divided by their number (0 if none) -> 1 x 1.
template <class Scalar>
ad::Var<Scalar> masked_smooth_l1_mean(ad::Var<Scalar> prediction, const StepTargets<Scalar>& targets) {
  ad::Tape<Scalar>& tape = *prediction.tape;
  const ad::Var<Scalar> error = ad::smooth_l1(prediction, tape.constant(targets.position), Scalar(1));
  const Scalar inverse_count = targets.num_valid > 0 ? Scalar(1) / Scalar(targets.num_valid) : Scalar(0);
  return ad::scale(ad::sum(ad::masked_fill(error, targets.missing, Scalar(0))), inverse_count);
}

/// Throws unless v is a variable of `tape` with the given shape.
template <class Scalar>
void check_variable(ad::Var<Scalar> v, const ad::Tape<Scalar>* tape, const char* name, Index rows, Index cols,
                    const char* meaning) {
  const std::string what = std::string("progd_loss: ") + name;
  if (!v.valid() || v.tape != tape) throw dyngraph::Error(what + " is not a variable of the tape of joint");
  v.tape->check_var(v, what.c_str());
  if (v.rows() != rows || v.cols() != cols)
    throw dyngraph::Error(what + " is " + std::to_string(v.rows()) + "x" + std::to_string(v.cols()) + ", expected " +
                          std::to_string(rows) + "x" + std::to_string(cols) + " (" + meaning + ")");
}

/// Checks every shape of progd_loss's arguments and the ground truth at valid steps; returns P = T_f / tau.
template <class Scalar>
Index check_inputs(const dyngraph::ModeReplication& modes, Index tau, ad::Var<Scalar> joint,
                   ad::Var<Scalar> coarse, ad::Var<Scalar> marginal, ad::Var<Scalar> logits,
                   const LossTargets<Scalar>& targets) {
  using dyngraph::Error;
  const Index future_steps = targets.valid.cols(), n = modes.num_source_rows(), rows = modes.num_rows();
  if (future_steps < 1) throw Error("progd_loss: targets.valid has no columns, expected T_f >= 1 future steps");
  if (tau < 1 || future_steps % tau != 0)
    throw Error("progd_loss: steps_per_snapshot is " + std::to_string(tau) + ", expected a divisor of T_f = " +
                std::to_string(future_steps));
  if (targets.valid.rows() != n)
    throw Error("progd_loss: targets.valid has " + std::to_string(targets.valid.rows()) + " rows, expected " +
                std::to_string(n) + " (one per un-replicated agent)");
  if (targets.future.rows() != n || targets.future.cols() != 2 * future_steps)
    throw Error("progd_loss: targets.future is " + std::to_string(targets.future.rows()) + "x" +
                std::to_string(targets.future.cols()) + ", expected " + std::to_string(n) + "x" +
                std::to_string(2 * future_steps) + " (agents x 2 T_f)");
  const Index snapshots = future_steps / tau;
  const ad::Tape<Scalar>* tape = joint.tape;
  check_variable(joint, tape, "joint", rows, 2 * future_steps, "replicated rows x 2 T_f");
  if (coarse.valid()) check_variable(coarse, tape, "coarse", rows, 4 * snapshots, "replicated rows x 4 P");
  check_variable(marginal, tape, "marginal", rows, 2 * future_steps, "replicated rows x 2 T_f");
  check_variable(logits, tape, "logits", modes.num_scenarios(), modes.num_modes(), "scenarios x modes");
  for (Index i = 0; i < n; ++i)
    for (Index t = 0; t < future_steps; ++t)
      if (targets.valid(i, t) && !(std::isfinite(double(targets.future(i, 2 * t))) &&
                                   std::isfinite(double(targets.future(i, 2 * t + 1)))))
        throw Error("progd_loss: targets.future of agent " + std::to_string(i) + " at future step " +
                    std::to_string(t + 1) + " is not finite but marked valid");
  return snapshots;
}

/// The rows the loss terms compare with the ground truth.
struct Selection {
  std::vector<Index> best_mode;         ///< k*_b per scenario, -1 without ground truth
  std::vector<Index> agents;            ///< un-replicated rows of the agents with some ground truth
  std::vector<Index> joint_rows;        ///< per agent: its row in mode k*_b
  std::vector<Index> marginal_rows;     ///< per agent: its row in its own best marginal mode
  std::vector<Index> scored_scenarios;  ///< scenarios with some ground truth
  std::vector<Index> scenario_modes;    ///< their k*_b
};

/// k*_b of every scenario and the marginal mode of every agent (see the file comment), on plain values.
template <class Scalar>
Selection select_modes(const dyngraph::ModeReplication& modes, const dyngraph::RowMatrix<Scalar>& joint,
                       const dyngraph::RowMatrix<Scalar>& marginal, const LossTargets<Scalar>& targets) {
  const Index final_step = targets.valid.cols() - 1, num_modes = modes.num_modes();
  Selection out;
  out.best_mode.assign(static_cast<std::size_t>(modes.num_scenarios()), -1);
  for (Index b = 0; b < modes.num_scenarios(); ++b) {
    const Index first = modes.offsets()[static_cast<std::size_t>(b)], count = modes.num_agents(b);
    std::vector<Index> step(static_cast<std::size_t>(count));
    bool any_final = false, any_valid = false;
    for (Index slot = 0; slot < count; ++slot) {
      const Index s = selection_step(targets.valid, first + slot);
      step[static_cast<std::size_t>(slot)] = s;
      any_final = any_final || s == final_step;
      any_valid = any_valid || s >= 0;
    }
    if (!any_valid) continue;
    const Index best = argmin_mode(num_modes, [&](Index k) {
      double cost = 0.0;
      for (Index slot = 0; slot < count; ++slot) {
        const Index s = step[static_cast<std::size_t>(slot)];
        if (any_final ? s == final_step : s >= 0)
          cost += displacement(joint, modes.row(b, k, slot), targets.future, first + slot, s);
      }
      return cost;
    });
    out.best_mode[static_cast<std::size_t>(b)] = best;
    out.scored_scenarios.push_back(b);
    out.scenario_modes.push_back(best);
    for (Index slot = 0; slot < count; ++slot) {
      const Index s = step[static_cast<std::size_t>(slot)];
      if (s < 0) continue;
      out.agents.push_back(first + slot);
      out.joint_rows.push_back(modes.row(b, best, slot));
      const Index own = argmin_mode(num_modes, [&](Index k) {
        return displacement(marginal, modes.row(b, k, slot), targets.future, first + slot, s);
      });
      out.marginal_rows.push_back(modes.row(b, own, slot));
    }
  }
  return out;
}

/// The 0-based future steps of the coarse points: per interval p its midpoint tau p + max(tau / 2, 1) and its
/// last step tau (p + 1) (1-based), in the column order of `coarse`.
inline std::vector<Index> coarse_steps(Index tau, Index snapshots) {
  std::vector<Index> steps;
  for (Index p = 0; p < snapshots; ++p) {
    steps.push_back(tau * p + std::max<Index>(tau / 2, 1) - 1);
    steps.push_back(tau * (p + 1) - 1);
  }
  return steps;
}

}  // namespace detail

/// ProgD's loss (see the file comment). steps_per_snapshot tau >= 1 must divide T_f = targets.valid.cols() >= 1;
/// P = T_f / tau. With R = modes.num_rows(), B scenarios, K modes, n = modes.num_source_rows():
///   joint     R x (2 T_f)  joint prediction of each (agent, mode), absolute scene-frame positions in metres;
///   coarse    R x (4 P)    per interval p: midpoint (x, y) then last point (x, y), absolute positions; an
///                          invalid Var (a single-scale decoder has no coarse points) makes L_mid 0;
///   marginal  R x (2 T_f)  the K marginal predictions of each agent (mode k of agent i at row(b, k, i));
///   logits    B x K        mode logits;
///   targets   future n x (2 T_f), valid n x T_f.
/// All four variables must be on one tape; the terms are new 1 x 1 nodes on it (backward accumulates into the
/// chosen rows only). Throws dyngraph::Error naming the argument and the expected shape on a mismatch, and on a
/// non-finite ground-truth entry at a valid step.
template <class Scalar>
LossTerms<Scalar> progd_loss(const dyngraph::ModeReplication& modes, dyngraph::Index steps_per_snapshot,
                             ad::Var<Scalar> joint, ad::Var<Scalar> coarse, ad::Var<Scalar> marginal,
                             ad::Var<Scalar> logits, const LossTargets<Scalar>& targets,
                             const LossWeights& weights = {}) {
  using Rows = std::span<const dyngraph::Index>;
  const dyngraph::Index snapshots =
      detail::check_inputs(modes, steps_per_snapshot, joint, coarse, marginal, logits, targets);
  detail::Selection chosen = detail::select_modes(modes, joint.value(), marginal.value(), targets);
  std::vector<dyngraph::Index> all_steps(static_cast<std::size_t>(targets.valid.cols()));
  std::iota(all_steps.begin(), all_steps.end(), dyngraph::Index{0});
  const auto trajectory = detail::targets_at_steps(targets, chosen.agents, all_steps);
  const auto coarse_points =
      detail::targets_at_steps(targets, chosen.agents, detail::coarse_steps(steps_per_snapshot, snapshots));

  LossTerms<Scalar> terms;
  terms.best_mode = std::move(chosen.best_mode);
  terms.joint = detail::masked_smooth_l1_mean(ad::gather_rows(joint, Rows(chosen.joint_rows)), trajectory);
  terms.mid = coarse.valid()
                  ? detail::masked_smooth_l1_mean(ad::gather_rows(coarse, Rows(chosen.joint_rows)), coarse_points)
                  : joint.tape->constant(dyngraph::RowMatrix<Scalar>::Zero(1, 1));
  terms.marginal = detail::masked_smooth_l1_mean(ad::gather_rows(marginal, Rows(chosen.marginal_rows)), trajectory);
  terms.classification = ad::mean(
      ad::cross_entropy(ad::gather_rows(logits, Rows(chosen.scored_scenarios)), Rows(chosen.scenario_modes)));
  terms.total = ad::add(ad::add(terms.joint, ad::scale(terms.mid, Scalar(weights.mid))),
                        ad::add(ad::scale(terms.marginal, Scalar(weights.marginal)),
                                ad::scale(terms.classification, Scalar(weights.classification))));
  return terms;
}

// The float instantiations of this header: extern with PROGD_COMPILED, defined once in the
// dyngraph::progd_compiled library (see progd/explicit_instantiation.hpp).
#define PROGD_INSTANTIATIONS_LOSSES(PREFIX, Scalar) \
  PREFIX template struct LossTargets<Scalar>; \
  PREFIX template struct LossTerms<Scalar>; \
  PREFIX template LossTerms<Scalar> progd_loss<Scalar>(const dyngraph::ModeReplication&, dyngraph::Index, ad::Var<Scalar>, ad::Var<Scalar>, ad::Var<Scalar>, ad::Var<Scalar>, const LossTargets<Scalar>&, const LossWeights&);
PROGD_EXTERN_FLOAT(PROGD_INSTANTIATIONS_LOSSES)

}  // namespace progd
