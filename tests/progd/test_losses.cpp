#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "dyngraph/autodiff/check_gradients.hpp"
#include "progd/losses.hpp"

using dyngraph::Index;
using dyngraph::ModeReplication;
using dyngraph::RowMatrix;
namespace ad = dyngraph::ad;

namespace {

template <class Scalar>
RowMatrix<Scalar> matrix(Index rows, Index cols, std::initializer_list<double> values) {
  REQUIRE(static_cast<Index>(values.size()) == rows * cols);
  RowMatrix<Scalar> m(rows, cols);
  Index k = 0;
  for (double v : values) m.data()[k++] = static_cast<Scalar>(v);
  return m;
}

// ---- The hand-computed case: B = 2, K = 2, T_f = 4, tau = 2 (P = 2).
// Scenario 0 has agents 0 and 1, scenario 1 agent 2, so offsets {0, 2, 3} and rows
//   0 = (b0, k0, agent 0), 1 = (b0, k0, agent 1), 2 = (b0, k1, agent 0), 3 = (b0, k1, agent 1),
//   4 = (b1, k0, agent 2), 5 = (b1, k1, agent 2).
// Agent 1 has no ground truth at T_f (NaN there), so k*_0 uses agent 0 alone: mode 0 ends at (4, 0) exactly,
// mode 1 at (5.5, 0), so k*_0 = 0 (had agent 1 been counted at its step 3, mode 0 would cost 0 + 2 > 1.5 + 0).
// Scenario 1: mode 0 ends 3 m off, mode 1 0.5 m off, so k*_1 = 1. Smooth L1 (beta 1) of an error d is 0.5 d^2
// below 1 and |d| - 0.5 above; valid entries: 8 + 6 + 8 = 22.
const double no_truth = std::numeric_limits<double>::quiet_NaN();
const std::vector<Index> hand_offsets{0, 2, 3};

template <class Scalar>
progd::LossTargets<Scalar> hand_targets() {
  progd::LossTargets<Scalar> t;
  t.future = matrix<Scalar>(3, 8, {1, 0, 2, 0, 3, 0, 4, 0,  //
                                   0, 1, 0, 2, 0, 3, no_truth, no_truth,  //
                                   1, 1, 2, 2, 3, 3, 4, 4});
  t.valid = ad::Mask::Constant(3, 4, true);
  t.valid(1, 3) = false;
  return t;
}

template <class Scalar>
RowMatrix<Scalar> hand_joint() {
  return matrix<Scalar>(6, 8, {1.5, 0, 2, 0, 3, 3, 4, 0,    // errors 0.5 (0.125) and 3 (2.5): 2.625
                               0, 1, 0, 2.5, -2, 3, 100, 100,  // 0.5 (0.125), 2 (1.5), step 4 invalid: 1.625
                               1, 0, 2, 0, 3, 0, 5.5, 0,    // mode 1, not chosen
                               0, 1, 0, 2, 0, 3, 0, 4,      // mode 1, not chosen
                               1, 1, 2, 2, 3, 3, 4, 7,      // mode 0, not chosen
                               1, 1, 2, 2, 3, 3, 4, 4.5});  // 0.5 (0.125)
}

// Columns per interval p: midpoint (step 2p + 1), then last point (step 2p + 2); so steps 1, 2, 3, 4.
template <class Scalar>
RowMatrix<Scalar> hand_coarse() {
  return matrix<Scalar>(6, 8, {1, 0, 2, 0, 3, 0, 4, -2,        // 2 (1.5)
                               0, 1, 0.4, 2, 0, 3, 50, 50,     // 0.4 (0.08), step 4 invalid
                               1000, 0, 0, 0, 0, 0, 0, 0,      // not chosen
                               1000, 0, 0, 0, 0, 0, 0, 0,      // not chosen
                               1000, 0, 0, 0, 0, 0, 0, 0,      // not chosen
                               1, 1, 2, 2, 3, 3.2, 4, 4});     // 0.2 (0.02)
}

// Own best marginal modes: agent 0 mode 1 (0.5 m off at T_f against 1 m), agent 1 mode 0 (judged at its last
// valid step 3: 0 m against 1 m), agent 2 mode 0 (0 m against 1 m).
template <class Scalar>
RowMatrix<Scalar> hand_marginal() {
  return matrix<Scalar>(6, 8, {1, 0, 2, 0, 3, 0, 4, 1,      // agent 0 mode 0
                               0, 1.5, 0, 2, 0, 3, 9, 9,    // agent 1 mode 0: 0.5 (0.125)
                               1, 0, 2, 0, 3, 0, 4, 0.5,    // agent 0 mode 1: 0.5 (0.125)
                               0, 1, 0, 2, 1, 3, 0, 4,      // agent 1 mode 1
                               1, 1, 2, 4, 3, 3, 4, 4,      // agent 2 mode 0: 2 (1.5)
                               1, 1, 2, 2, 3, 3, 5, 4});    // agent 2 mode 1
}

template <class Scalar>
RowMatrix<Scalar> hand_logits() {
  return matrix<Scalar>(2, 2, {0, 0, 0, std::log(3.0)});  // softmax (1/2, 1/2) and (1/4, 3/4)
}

const progd::LossWeights hand_weights{.mid = 0.5, .marginal = 2.0, .classification = 0.25};

// ---- Brute-force oracle: plain loops over scalars, no tape, no ModeReplication.
struct OracleTerms {
  double total = 0, joint = 0, mid = 0, marginal = 0, classification = 0;
  std::vector<Index> best_mode;
  std::vector<Index> marginal_mode;  // per agent with some ground truth, in row order
};

double smooth_l1_by_hand(double d) {
  d = std::abs(d);
  return d < 1.0 ? 0.5 * d * d : d - 0.5;
}

struct Instance {
  Index num_modes = 0, tau = 0;
  std::vector<Index> offsets;
  RowMatrix<double> joint, coarse, marginal, logits;
  progd::LossTargets<double> targets;
};

OracleTerms brute_force(const Instance& in, const progd::LossWeights& w) {
  const Index K = in.num_modes, T = in.targets.valid.cols(), P = T / in.tau;
  const auto& gt = in.targets.future;
  const auto& valid = in.targets.valid;
  auto fde = [&](const RowMatrix<double>& pred, Index r, Index i, Index t) {
    const double dx = pred(r, 2 * t) - gt(i, 2 * t), dy = pred(r, 2 * t + 1) - gt(i, 2 * t + 1);
    return std::sqrt(dx * dx + dy * dy);
  };
  OracleTerms o;
  double joint_sum = 0, mid_sum = 0, marginal_sum = 0, ce_sum = 0;
  Index count = 0, mid_count = 0, scenarios = 0;
  for (std::size_t b = 0; b + 1 < in.offsets.size(); ++b) {
    const Index a0 = in.offsets[b], nb = in.offsets[b + 1] - a0, base = K * a0;
    std::vector<Index> last(static_cast<std::size_t>(nb), -1);
    bool has_final = false, has_any = false;
    for (Index s = 0; s < nb; ++s) {
      for (Index t = 0; t < T; ++t)
        if (valid(a0 + s, t)) last[static_cast<std::size_t>(s)] = t;
      has_final = has_final || valid(a0 + s, T - 1);
      has_any = has_any || last[static_cast<std::size_t>(s)] >= 0;
    }
    if (!has_any) {
      o.best_mode.push_back(-1);
      continue;
    }
    Index best = -1;
    double best_cost = 0;
    for (Index k = 0; k < K; ++k) {
      double cost = 0;
      for (Index s = 0; s < nb; ++s) {
        if (has_final && valid(a0 + s, T - 1)) cost += fde(in.joint, base + k * nb + s, a0 + s, T - 1);
        if (!has_final && last[static_cast<std::size_t>(s)] >= 0)
          cost += fde(in.joint, base + k * nb + s, a0 + s, last[static_cast<std::size_t>(s)]);
      }
      if (best < 0 || cost < best_cost) {
        best = k;
        best_cost = cost;
      }
    }
    o.best_mode.push_back(best);
    double lse_max = in.logits(static_cast<Index>(b), 0);
    for (Index k = 1; k < K; ++k) lse_max = std::max(lse_max, in.logits(static_cast<Index>(b), k));
    double lse = 0;
    for (Index k = 0; k < K; ++k) lse += std::exp(in.logits(static_cast<Index>(b), k) - lse_max);
    ce_sum += lse_max + std::log(lse) - in.logits(static_cast<Index>(b), best);
    ++scenarios;
    for (Index s = 0; s < nb; ++s) {
      const Index i = a0 + s, anchor = last[static_cast<std::size_t>(s)];
      if (anchor < 0) continue;
      const Index r = base + best * nb + s;
      Index own = 0;
      for (Index k = 1; k < K; ++k)
        if (fde(in.marginal, base + k * nb + s, i, anchor) < fde(in.marginal, base + own * nb + s, i, anchor)) own = k;
      o.marginal_mode.push_back(own);
      const Index rm = base + own * nb + s;
      for (Index t = 0; t < T; ++t)
        if (valid(i, t))
          for (Index c = 0; c < 2; ++c) {
            joint_sum += smooth_l1_by_hand(in.joint(r, 2 * t + c) - gt(i, 2 * t + c));
            marginal_sum += smooth_l1_by_hand(in.marginal(rm, 2 * t + c) - gt(i, 2 * t + c));
            ++count;
          }
      for (Index p = 0; p < P; ++p) {
        // 1-based steps: midpoint tau p + tau / 2 (the step itself when tau = 1), last tau (p + 1).
        const Index mid_step = in.tau == 1 ? p + 1 : in.tau * p + in.tau / 2;
        const Index points[2] = {mid_step, in.tau * (p + 1)};
        for (Index q = 0; q < 2; ++q) {
          const Index t = points[q] - 1;
          if (!valid(i, t)) continue;
          for (Index c = 0; c < 2; ++c) {
            mid_sum += smooth_l1_by_hand(in.coarse(r, 4 * p + 2 * q + c) - gt(i, 2 * t + c));
            ++mid_count;
          }
        }
      }
    }
  }
  o.joint = count > 0 ? joint_sum / double(count) : 0.0;
  o.marginal = count > 0 ? marginal_sum / double(count) : 0.0;
  o.mid = mid_count > 0 ? mid_sum / double(mid_count) : 0.0;
  o.classification = scenarios > 0 ? ce_sum / double(scenarios) : 0.0;
  o.total = o.joint + w.mid * o.mid + w.marginal * o.marginal + w.classification * o.classification;
  return o;
}

// Random batch: 0..4 agents per scenario, ground truth with holes, missing final steps, agents without any
// ground truth, and one scenario without any final step; NaN at every invalid step. Predictions scatter about
// the ground truth by ~1.5 m so that smooth L1 sees both of its branches, but never within 0.01 of its kink
// |d| = 1 (exactly so for joint and marginal; for coarse when tau <= 3, where the interval start below is the
// midpoint).
Instance random_instance(std::mt19937_64& rng, Index num_scenarios, Index num_modes, Index future_steps, Index tau) {
  std::uniform_real_distribution<double> position(-10.0, 10.0), unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.5);
  auto noise = [&] {
    double d = normal(rng);
    while (std::abs(std::abs(d) - 1.0) < 0.01) d = normal(rng);
    return d;
  };
  std::uniform_int_distribution<Index> agents(0, 4);
  Instance in;
  in.num_modes = num_modes;
  in.tau = tau;
  in.offsets = {0};
  for (Index b = 0; b < num_scenarios; ++b) in.offsets.push_back(in.offsets.back() + agents(rng));
  const Index n = in.offsets.back(), R = num_modes * n, T = future_steps;
  in.targets.future.resize(n, 2 * T);
  in.targets.valid = ad::Mask::Constant(n, T, true);
  for (Index i = 0; i < n; ++i) {
    const double pattern = unit(rng);
    for (Index t = 0; t < T; ++t) {
      if (pattern < 0.1) in.targets.valid(i, t) = false;                         // no ground truth at all
      else if (pattern < 0.35) in.targets.valid(i, t) = t < T / 2;               // track ends early
      else if (pattern < 0.5) in.targets.valid(i, t) = unit(rng) < 0.6;          // holes
    }
  }
  if (num_scenarios > 1)  // scenario 1: nobody has ground truth at T_f
    for (Index i = in.offsets[1]; i < in.offsets[2]; ++i) in.targets.valid(i, T - 1) = false;
  for (Index i = 0; i < n; ++i)
    for (Index t = 0; t < T; ++t)
      for (Index c = 0; c < 2; ++c) in.targets.future(i, 2 * t + c) = in.targets.valid(i, t) ? position(rng) : no_truth;
  auto around_truth = [&](Index cols, auto step_of_column) {
    RowMatrix<double> m(R, cols);
    for (std::size_t b = 0; b + 1 < in.offsets.size(); ++b) {
      const Index nb = in.offsets[b + 1] - in.offsets[b];
      for (Index k = 0; k < num_modes; ++k)
        for (Index s = 0; s < nb; ++s)
          for (Index j = 0; j < cols; ++j) {
            const Index i = in.offsets[b] + s, t = step_of_column(j);
            const double truth = in.targets.valid(i, t) ? in.targets.future(i, 2 * t + j % 2) : 0.0;
            m(num_modes * in.offsets[b] + k * nb + s, j) = truth + noise();
          }
    }
    return m;
  };
  in.joint = around_truth(2 * T, [](Index j) { return j / 2; });
  in.marginal = around_truth(2 * T, [](Index j) { return j / 2; });
  in.coarse = around_truth(4 * (T / tau), [tau](Index j) { return j % 4 < 2 ? tau * (j / 4) : tau * (j / 4 + 1) - 1; });
  in.logits.resize(num_scenarios, num_modes);
  for (Index k = 0; k < in.logits.size(); ++k) in.logits.data()[k] = noise();
  return in;
}

template <class Scalar>
progd::LossTerms<Scalar> tape_loss(const ModeReplication& modes, Index tau,
                                   const std::vector<ad::Var<Scalar>>& v, const progd::LossTargets<Scalar>& targets,
                                   const progd::LossWeights& weights) {
  return progd::progd_loss(modes, tau, v[0], v[1], v[2], v[3], targets, weights);
}

std::string loss_error(auto&& f) {
  try {
    f();
  } catch (const dyngraph::Error& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE_TEMPLATE("progd_loss: hand-computed batch of two scenarios", Scalar, float, double) {
  const ModeReplication modes(2, hand_offsets);
  ad::Tape<Scalar> tape;
  const std::vector<ad::Var<Scalar>> v{tape.input(hand_joint<Scalar>()), tape.input(hand_coarse<Scalar>()),
                                       tape.input(hand_marginal<Scalar>()), tape.input(hand_logits<Scalar>())};
  const auto targets = hand_targets<Scalar>();
  const auto terms = tape_loss(modes, 2, v, targets, hand_weights);
  const double eps = std::is_same_v<Scalar, float> ? 1e-6 : 1e-13;
  CHECK(terms.best_mode == std::vector<Index>{0, 1});
  CHECK(double(terms.joint.value()(0, 0)) == doctest::Approx((2.625 + 1.625 + 0.125) / 22).epsilon(eps));
  CHECK(double(terms.mid.value()(0, 0)) == doctest::Approx((1.5 + 0.08 + 0.02) / 22).epsilon(eps));
  CHECK(double(terms.marginal.value()(0, 0)) == doctest::Approx((0.125 + 0.125 + 1.5) / 22).epsilon(eps));
  const double cls = (std::log(2.0) + std::log(4.0 / 3.0)) / 2;
  CHECK(double(terms.classification.value()(0, 0)) == doctest::Approx(cls).epsilon(eps));
  CHECK(double(terms.total.value()(0, 0)) ==
        doctest::Approx(4.375 / 22 + 0.5 * 1.6 / 22 + 2.0 * 1.75 / 22 + 0.25 * cls).epsilon(eps));

  // d total / d prediction = weight * smooth L1 slope (d, or its sign above 1) / 22 on the chosen rows only.
  tape.backward(terms.total, RowMatrix<Scalar>::Ones(1, 1));
  const RowMatrix<double> joint_grad = matrix<double>(6, 8, {0.5, 0, 0, 0, 0, 1, 0, 0,    //
                                                0, 0, 0, 0.5, -1, 0, 0, 0,   // nothing at the invalid step
                                                0, 0, 0, 0, 0, 0, 0, 0,      //
                                                0, 0, 0, 0, 0, 0, 0, 0,      //
                                                0, 0, 0, 0, 0, 0, 0, 0,      //
                                                0, 0, 0, 0, 0, 0, 0, 0.5}) / 22.0;
  const RowMatrix<double> coarse_grad = matrix<double>(6, 8, {0, 0, 0, 0, 0, 0, 0, -1,    //
                                                 0, 0, 0.4, 0, 0, 0, 0, 0,   //
                                                 0, 0, 0, 0, 0, 0, 0, 0,     //
                                                 0, 0, 0, 0, 0, 0, 0, 0,     //
                                                 0, 0, 0, 0, 0, 0, 0, 0,     //
                                                 0, 0, 0, 0, 0, 0.2, 0, 0}) * (0.5 / 22.0);
  const RowMatrix<double> marginal_grad = matrix<double>(6, 8, {0, 0, 0, 0, 0, 0, 0, 0,     //
                                                   0, 0.5, 0, 0, 0, 0, 0, 0,   //
                                                   0, 0, 0, 0, 0, 0, 0, 0.5,   //
                                                   0, 0, 0, 0, 0, 0, 0, 0,     //
                                                   0, 0, 0, 1, 0, 0, 0, 0,     //
                                                   0, 0, 0, 0, 0, 0, 0, 0}) * (2.0 / 22.0);
  // Cross-entropy: (softmax - one-hot of k*) / 2 scenarios.
  const RowMatrix<double> logits_grad = matrix<double>(2, 2, {-0.25, 0.25, 0.125, -0.125}) * 0.25;
  const double tol = std::is_same_v<Scalar, float> ? 1e-6 : 1e-14;
  CHECK((v[0].grad().template cast<double>() - joint_grad).cwiseAbs().maxCoeff() < tol);
  CHECK((v[1].grad().template cast<double>() - coarse_grad).cwiseAbs().maxCoeff() < tol);
  CHECK((v[2].grad().template cast<double>() - marginal_grad).cwiseAbs().maxCoeff() < tol);
  CHECK((v[3].grad().template cast<double>() - logits_grad).cwiseAbs().maxCoeff() < tol);
}

TEST_CASE("progd_loss: without ground truth at T_f an agent's last valid step chooses the mode") {
  // One scenario, K = 2, T_f = 3, tau = 1 (each coarse midpoint and last point is the step itself).
  // Agent 0 is valid at steps 1, 2; agent 1 at step 1 only; agent 2 never (left out of everything).
  // At those last valid steps, mode 0: 1 m + 0 m = 1; mode 1: 0.5 m + 0.3 m = 0.8, so k* = 1 (at T_f, where
  // nobody has ground truth, every mode would cost 0 and mode 0 would win).
  const ModeReplication modes(2, std::vector<Index>{0, 3});
  progd::LossTargets<double> targets;
  targets.future = matrix<double>(3, 6, {0, 0, 1, 0, no_truth, no_truth,  //
                                         5, 5, no_truth, no_truth, no_truth, no_truth,  //
                                         no_truth, no_truth, no_truth, no_truth, no_truth, no_truth});
  targets.valid = ad::Mask::Constant(3, 3, false);
  targets.valid(0, 0) = targets.valid(0, 1) = targets.valid(1, 0) = true;
  // Rows: 0-2 mode 0 (agents 0, 1, 2), 3-5 mode 1.
  const auto joint = matrix<double>(6, 6, {0, 0, 1, 1, 7, 7,    //
                                           5, 5, 7, 7, 7, 7,    //
                                           9, 9, 9, 9, 9, 9,    // no ground truth
                                           0, 0, 1, 0.5, 7, 7,  // error 0.5 at step 2 (0.125)
                                           5, 5.3, 7, 7, 7, 7,  // error 0.3 at step 1 (0.045)
                                           9, 9, 9, 9, 9, 9});
  // tau = 1: the midpoint and the last point of interval p are both step p + 1; repeat the joint positions.
  RowMatrix<double> coarse_points(6, 12);
  for (Index r = 0; r < 6; ++r)
    for (Index p = 0; p < 3; ++p)
      coarse_points.block(r, 4 * p, 1, 4) << joint(r, 2 * p), joint(r, 2 * p + 1), joint(r, 2 * p), joint(r, 2 * p + 1);
  ad::Tape<double> tape;
  const auto logits = matrix<double>(1, 2, {1.0, 1.0});
  const auto terms = progd::progd_loss(modes, 1, tape.input(joint), tape.input(coarse_points), tape.input(joint),
                                       tape.input(logits), targets, {});
  CHECK(terms.best_mode == std::vector<Index>{1});
  // Valid entries: agent 0 two steps, agent 1 one step -> 6 (12 coarse entries: each step is midpoint and last).
  CHECK(terms.joint.value()(0, 0) == doctest::Approx((0.125 + 0.045) / 6));
  CHECK(terms.mid.value()(0, 0) == doctest::Approx(2 * (0.125 + 0.045) / 12));
  // Marginal modes per agent: agent 0 mode 1 (0.5 m at step 2), agent 1 mode 0 (exact at step 1).
  CHECK(terms.marginal.value()(0, 0) == doctest::Approx(0.125 / 6));
  CHECK(terms.classification.value()(0, 0) == doctest::Approx(std::log(2.0)));
}

TEST_CASE("progd_loss: on ties the first mode wins") {
  // One agent, T_f = 1, K = 3: modes 1 and 2 are both 1 m off (mode 0 2 m), for the joint and the marginal.
  const ModeReplication modes(3, std::vector<Index>{0, 1});
  progd::LossTargets<double> targets{matrix<double>(1, 2, {0, 0}), ad::Mask::Constant(1, 1, true)};
  ad::Tape<double> tape;
  const auto joint = tape.input(matrix<double>(3, 2, {2, 0, 0, 1, 1, 0}));
  const auto marginal = tape.input(matrix<double>(3, 2, {0, 2, 1, 0, 0, -1}));
  const auto terms = progd::progd_loss(modes, 1, joint, tape.input(RowMatrix<double>::Zero(3, 4)), marginal,
                                       tape.input(RowMatrix<double>::Zero(1, 3)), targets, {});
  CHECK(terms.best_mode == std::vector<Index>{1});
  tape.backward(terms.total, RowMatrix<double>::Ones(1, 1));
  // Smooth L1 slope at d = 1 is 1, over 2 entries: only row 1 of each receives a gradient.
  CHECK(joint.grad() == matrix<double>(3, 2, {0, 0, 0, 0.5, 0, 0}));
  CHECK(marginal.grad() == matrix<double>(3, 2, {0, 0, 0.5, 0, 0, 0}));
}

TEST_CASE("progd_loss: equals a brute-force oracle on random batches") {
  std::mt19937_64 rng(20261216);
  const progd::LossWeights weights{.mid = 0.7, .marginal = 1.3, .classification = 0.4};
  int compared = 0;
  for (const Index tau : {1, 2, 3, 6})
    for (int round = 0; round < 25; ++round) {
      const Instance in = random_instance(rng, 1 + round % 5, 3, 6, tau);
      const OracleTerms expected = brute_force(in, weights);
      const ModeReplication modes(in.num_modes, in.offsets);
      ad::Tape<double> tape;
      const std::vector<ad::Var<double>> v{tape.input(in.joint), tape.input(in.coarse), tape.input(in.marginal),
                                           tape.input(in.logits)};
      const auto terms = tape_loss(modes, tau, v, in.targets, weights);
      CAPTURE(tau);
      CAPTURE(round);
      CHECK(terms.best_mode == expected.best_mode);
      CHECK(terms.joint.value()(0, 0) == doctest::Approx(expected.joint).epsilon(1e-12));
      CHECK(terms.mid.value()(0, 0) == doctest::Approx(expected.mid).epsilon(1e-12));
      CHECK(terms.marginal.value()(0, 0) == doctest::Approx(expected.marginal).epsilon(1e-12));
      CHECK(terms.classification.value()(0, 0) == doctest::Approx(expected.classification).epsilon(1e-12));
      CHECK(terms.total.value()(0, 0) == doctest::Approx(expected.total).epsilon(1e-12));
      CHECK(std::isfinite(terms.total.value()(0, 0)));
      ++compared;
    }
  CHECK(compared == 100);
}

TEST_CASE("progd_loss: a single-scale decoder (no coarse points) has L_mid = 0 and the other terms unchanged") {
  std::mt19937_64 rng(7);
  const progd::LossWeights weights{.mid = 0.7, .marginal = 1.3, .classification = 0.4};
  const Instance in = random_instance(rng, 3, 3, 6, 2);
  const OracleTerms expected = brute_force(in, weights);
  const ModeReplication modes(in.num_modes, in.offsets);
  ad::Tape<double> tape;
  const auto terms = progd::progd_loss<double>(modes, 2, tape.input(in.joint), ad::Var<double>{},
                                               tape.input(in.marginal), tape.input(in.logits), in.targets, weights);
  CHECK(terms.mid.value()(0, 0) == 0.0);
  CHECK(terms.joint.value()(0, 0) == doctest::Approx(expected.joint).epsilon(1e-12));
  CHECK(terms.total.value()(0, 0) ==
        doctest::Approx(expected.total - weights.mid * expected.mid).epsilon(1e-12));
}

TEST_CASE("progd_loss: gradients of the total match finite differences") {
  // A random batch whose mode choices stay when any one prediction entry moves by 1e-3 (100 times the
  // finite-difference step), away from the smooth L1 kink (see random_instance), so central differences see a
  // smooth function.
  std::mt19937_64 rng(7);
  const progd::LossWeights weights{.mid = 0.7, .marginal = 1.3, .classification = 0.4};
  auto margins_ok = [&](const Instance& in) {
    const OracleTerms base = brute_force(in, weights);
    for (const double delta : {1e-3, -1e-3})
      for (RowMatrix<double> Instance::*member : {&Instance::joint, &Instance::marginal}) {
        Instance moved = in;
        for (Index k = 0; k < (moved.*member).size(); ++k) {
          (moved.*member).data()[k] += delta;
          const OracleTerms o = brute_force(moved, weights);
          (moved.*member).data()[k] -= delta;
          if (o.best_mode != base.best_mode || o.marginal_mode != base.marginal_mode) return false;
        }
      }
    return true;
  };
  Instance in;
  bool found = false;
  for (int attempt = 0; attempt < 50 && !found; ++attempt) {
    in = random_instance(rng, 3, 3, 4, 2);
    found = in.offsets.back() > 2 && margins_ok(in);
  }
  REQUIRE(found);
  const ModeReplication modes(in.num_modes, in.offsets);
  const auto result = ad::check_gradients(
      [&](ad::Tape<double>&, const std::vector<ad::Var<double>>& v) {
        return tape_loss(modes, in.tau, v, in.targets, weights).total;
      },
      {in.joint, in.coarse, in.marginal, in.logits});
  CAPTURE(result.report);
  CHECK(result.ok);
}

TEST_CASE("progd_loss: shape mismatches name the argument and the expected shape") {
  const ModeReplication modes(2, hand_offsets);
  const auto targets = hand_targets<double>();
  ad::Tape<double> tape;
  const auto joint = tape.input(hand_joint<double>()), coarse = tape.input(hand_coarse<double>());
  const auto marginal = tape.input(hand_marginal<double>()), logits = tape.input(hand_logits<double>());
  auto loss = [&](ad::Var<double> j, ad::Var<double> c, ad::Var<double> m, ad::Var<double> l, Index tau,
                  const progd::LossTargets<double>& t) {
    return loss_error([&] { (void)progd::progd_loss(modes, tau, j, c, m, l, t, {}); });
  };
  const auto short_rows = tape.input(RowMatrix<double>::Zero(5, 8));
  CHECK(loss(short_rows, coarse, marginal, logits, 2, targets) ==
        "progd_loss: joint is 5x8, expected 6x8 (replicated rows x 2 T_f)");
  CHECK(loss(joint, short_rows, marginal, logits, 2, targets) ==
        "progd_loss: coarse is 5x8, expected 6x8 (replicated rows x 4 P)");
  CHECK(loss(joint, coarse, joint, logits, 4, targets) ==
        "progd_loss: coarse is 6x8, expected 6x4 (replicated rows x 4 P)");
  CHECK(loss(joint, coarse, short_rows, logits, 2, targets) ==
        "progd_loss: marginal is 5x8, expected 6x8 (replicated rows x 2 T_f)");
  CHECK(loss(joint, coarse, marginal, tape.input(RowMatrix<double>::Zero(2, 3)), 2, targets) ==
        "progd_loss: logits is 2x3, expected 2x2 (scenarios x modes)");
  CHECK(loss(joint, coarse, marginal, logits, 3, targets) ==
        "progd_loss: steps_per_snapshot is 3, expected a divisor of T_f = 4");
  CHECK(loss(joint, coarse, marginal, logits, 0, targets) ==
        "progd_loss: steps_per_snapshot is 0, expected a divisor of T_f = 4");
  auto wrong = targets;
  wrong.future = RowMatrix<double>::Zero(3, 6);
  CHECK(loss(joint, coarse, marginal, logits, 2, wrong) ==
        "progd_loss: targets.future is 3x6, expected 3x8 (agents x 2 T_f)");
  wrong = targets;
  wrong.valid = ad::Mask::Constant(2, 4, true);
  CHECK(loss(joint, coarse, marginal, logits, 2, wrong) ==
        "progd_loss: targets.valid has 2 rows, expected 3 (one per un-replicated agent)");
  wrong = targets;
  wrong.valid(1, 3) = true;  // NaN there
  CHECK(loss(joint, coarse, marginal, logits, 2, wrong) ==
        "progd_loss: targets.future of agent 1 at future step 4 is not finite but marked valid");
  ad::Tape<double> other;
  CHECK(loss(joint, coarse, marginal, other.input(hand_logits<double>()), 2, targets) ==
        "progd_loss: logits is not a variable of the tape of joint");
}

TEST_CASE("progd_loss: a batch without ground truth gives zero terms and no best modes") {
  const ModeReplication modes(2, std::vector<Index>{0, 1, 1});
  progd::LossTargets<double> targets;
  targets.future = RowMatrix<double>::Constant(1, 4, no_truth);
  targets.valid = ad::Mask::Constant(1, 2, false);
  ad::Tape<double> tape;
  const auto joint = tape.input(RowMatrix<double>::Ones(2, 4));
  const auto terms = progd::progd_loss(modes, 2, joint, tape.input(RowMatrix<double>::Ones(2, 4)),
                                       tape.input(RowMatrix<double>::Ones(2, 4)),
                                       tape.input(RowMatrix<double>::Ones(2, 2)), targets, {});
  CHECK(terms.best_mode == std::vector<Index>{-1, -1});
  CHECK(terms.total.value()(0, 0) == 0.0);
  tape.backward(terms.total, RowMatrix<double>::Ones(1, 1));
  CHECK((joint.grad().size() == 0 || joint.grad().isZero()));
}
