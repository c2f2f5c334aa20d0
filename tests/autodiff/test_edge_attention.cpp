// ad::edge_attention against the composition of the unfused operations it replaces (gather_add_rows, linear,
// gather_rows, mul, matmul with head-sum matrices, segment_softmax, scatter_add_rows): values and every gradient
// at tolerance in float and double, central finite differences in double, destinations without edges (also in a
// reused tape buffer), a single edge, ties, bit-identical results at 1, 2 and 3 intra-op threads (and the
// composition's at 2), and the argument errors.
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <span>
#include <vector>

#include "autodiff_fixtures.hpp"
#include "dyngraph/autodiff.hpp"
#include "dyngraph/parallel.hpp"

using namespace dyngraph;
using namespace dyngraph::ad;
using namespace autodiff_test;

namespace {

// One attention problem: N destinations with d features, S senders, T edge types, E edges with p geometry
// features. The inputs in edge_attention's order: queries, key node / type / position, value node / type /
// position, geometry.
struct Problem {
  Index n, d, heads, senders, types, p;
  std::vector<Index> dst, sender, type;
  std::vector<RowMatrix<double>> inputs;
};

Problem make_problem(Index n, Index d, Index heads, Index senders, Index types, std::vector<Index> dst, unsigned seed) {
  Problem pr{n, d, heads, senders, types, 3, std::move(dst), {}, {}, {}};
  std::mt19937 g(seed);
  const Index e = static_cast<Index>(pr.dst.size());
  for (Index k = 0; k < e; ++k) {
    pr.sender.push_back(std::uniform_int_distribution<Index>(0, senders - 1)(g));
    pr.type.push_back(std::uniform_int_distribution<Index>(0, types - 1)(g));
  }
  pr.inputs = {rnd(n, d, seed + 1),       rnd(senders, d, seed + 2), rnd(types, d, seed + 3),
               rnd(d, pr.p, seed + 4),    rnd(senders, d, seed + 5), rnd(types, d, seed + 6),
               rnd(d, pr.p, seed + 7),    rnd(e, pr.p, seed + 8)};
  return pr;
}

template <class Scalar>
Var<Scalar> fused(const Problem& pr, const std::vector<Var<Scalar>>& v) {
  const Scalar scale = Scalar(1) / std::sqrt(static_cast<Scalar>(pr.d / pr.heads));
  return edge_attention<Scalar>(v[0], {v[1], v[2], v[3]}, {v[4], v[5], v[6]}, {pr.dst, pr.sender, pr.type, v[7]},
                                pr.heads, scale);
}

// The same function from the unfused operations (what GraphTransformerLayer recorded before edge_attention).
template <class Scalar>
Var<Scalar> composed(const Problem& pr, const std::vector<Var<Scalar>>& v) {
  Tape<Scalar>& t = *v[0].tape;
  const Index dh = pr.d / pr.heads;
  RowMatrix<Scalar> head_sum = RowMatrix<Scalar>::Zero(pr.d, pr.heads);
  for (Index c = 0; c < pr.d; ++c) head_sum(c, c / dh) = Scalar(1);
  const Var<Scalar> sum = t.constant(head_sum), spread = t.constant(head_sum.transpose());
  const Var<Scalar> k = add(gather_add_rows(v[1], pr.sender, v[2], pr.type), linear(v[7], v[3]));
  const Var<Scalar> val = add(gather_add_rows(v[4], pr.sender, v[5], pr.type), linear(v[7], v[6]));
  const Scalar scale_factor = Scalar(1) / std::sqrt(static_cast<Scalar>(dh));
  const Var<Scalar> scores = scale(matmul(mul(gather_rows(v[0], pr.dst), k), sum), scale_factor);
  const Var<Scalar> alpha = segment_softmax(scores, pr.dst, pr.n);
  return scatter_add_rows(mul(val, matmul(alpha, spread)), pr.dst, pr.n);
}

// The output's value and the gradient of every input under a fixed random cotangent.
template <class Scalar, class Op>
std::vector<RowMatrix<Scalar>> values_and_grads(const Problem& pr, const Op& op) {
  Tape<Scalar> tape;
  std::vector<Var<Scalar>> vars;
  for (const RowMatrix<double>& m : pr.inputs) vars.push_back(tape.input(m.cast<Scalar>()));
  const Var<Scalar> y = op(pr, vars);
  std::vector<RowMatrix<Scalar>> out{y.value()};
  tape.backward(y, rnd(y.rows(), y.cols(), 77).template cast<Scalar>());
  for (const Var<Scalar>& v : vars)
    out.push_back(v.grad().size() > 0 ? RowMatrix<Scalar>(v.grad()) : RowMatrix<Scalar>::Zero(v.rows(), v.cols()));
  return out;
}

// edge_attention's value and gradients equal the composition's within `tolerance` relative per matrix, relative
// to at least 1 (gradients that cancel to rounding noise, as at ties, are compared absolutely).
template <class Scalar>
void matches_composition(const Problem& pr, double tolerance) {
  const auto f = values_and_grads<Scalar>(pr, [](const Problem& q, const auto& v) { return fused<Scalar>(q, v); });
  const auto c = values_and_grads<Scalar>(pr, [](const Problem& q, const auto& v) { return composed<Scalar>(q, v); });
  REQUIRE(f.size() == c.size());
  for (std::size_t m = 0; m < f.size(); ++m) {
    CAPTURE(m);
    REQUIRE(f[m].rows() == c[m].rows());
    REQUIRE(f[m].cols() == c[m].cols());
    const double diff = (f[m] - c[m]).template cast<double>().norm();
    const double size = std::max(c[m].template cast<double>().norm(), 1.0);
    CHECK(diff / size <= tolerance);
  }
}

void finite_differences_agree(const Problem& pr) {
  const GradCheckResult r = check_gradients(
      GradFunction([&](Tape<double>&, const std::vector<Var<double>>& v) { return fused<double>(pr, v); }),
      pr.inputs);
  CHECK_MESSAGE(r.ok, r.report);
}

// Destinations 1 and 4 without edges, the others with 1 to 4 edges, edges not grouped by destination.
Problem small_problem(unsigned seed) { return make_problem(5, 8, 2, 4, 3, {0, 2, 3, 0, 2, 2, 3, 0, 0}, seed); }

}  // namespace

TEST_CASE("edge_attention equals the unfused composition (float and double), empty destinations get 0") {
  for (unsigned seed : {1u, 2u}) {
    CAPTURE(seed);
    const Problem pr = small_problem(seed * 10);
    matches_composition<double>(pr, 1e-13);
    matches_composition<float>(pr, 2e-6);
    Tape<double> t;
    std::vector<Var<double>> v;
    for (const auto& m : pr.inputs) v.push_back(t.input(m));
    const RowMatrix<double> y = fused<double>(pr, v).value();
    CHECK(y.row(1).isZero(0.0));
    CHECK(y.row(4).isZero(0.0));
  }
  // ProgD's road GCN shape (8 heads of 32) on a random graph with self-loops, and 2 heads of an odd width.
  std::mt19937 g(5);
  std::vector<Index> dst;
  for (Index k = 0; k < 300; ++k) dst.push_back(std::uniform_int_distribution<Index>(0, 79)(g));
  for (Index i = 0; i < 80; ++i) dst.push_back(i);
  matches_composition<double>(make_problem(80, 256, 8, 120, 5, dst, 31), 1e-13);
  matches_composition<float>(make_problem(80, 256, 8, 120, 5, dst, 31), 2e-6);
  matches_composition<float>(make_problem(80, 38, 2, 50, 2, dst, 41), 2e-6);
}

TEST_CASE("edge_attention: an empty destination's row is 0 in a reused tape buffer that held non-zero values") {
  // Tape::reset keeps node buffers, so the second recording's output lands in the first one's matrix, which
  // held a non-zero row for every destination.
  const Problem empty_rows = small_problem(120);
  Problem full = empty_rows;
  full.dst = {0, 1, 2, 3, 4, 2, 3, 0, 1};
  Tape<double> t;
  const auto record = [&](const Problem& pr) {
    std::vector<Var<double>> v;
    for (const auto& m : pr.inputs) v.push_back(t.input(m));
    return fused<double>(pr, v);
  };
  const Var<double> first = record(full);
  for (Index i = 0; i < full.n; ++i) REQUIRE_FALSE(first.value().row(i).isZero(0.0));
  const double* buffer = first.value().data();
  t.reset();
  const Var<double> second = record(empty_rows);
  REQUIRE(second.value().data() == buffer);
  CHECK(second.value().row(1).isZero(0.0));
  CHECK(second.value().row(4).isZero(0.0));
}

TEST_CASE("edge_attention: a single edge gets weight 1, ties share it equally") {
  // One edge: out(i) = v_e (softmax of one score is 1); the other destinations get 0.
  const Problem one = make_problem(3, 4, 2, 2, 1, {1}, 50);
  matches_composition<double>(one, 1e-13);
  Tape<double> t;
  std::vector<Var<double>> v;
  for (const auto& m : one.inputs) v.push_back(t.input(m));
  const RowMatrix<double> y = fused<double>(one, v).value();
  const RowMatrix<double> value_1 = one.inputs[4].row(one.sender[0]) + one.inputs[5].row(one.type[0]) +
                                    one.inputs[7].row(0) * one.inputs[6].transpose();
  CHECK((y.row(1) - value_1).norm() <= 1e-14 * value_1.norm());
  CHECK(y.row(0).isZero(0.0));
  // Ties: three edges with the same sender, type and geometry into one destination have equal scores; the
  // output is their common value, and the composition agrees on the gradients.
  Problem ties = make_problem(2, 6, 3, 3, 2, {1, 1, 1, 0}, 60);
  ties.sender = {2, 2, 2, 0};
  ties.type = {1, 1, 1, 0};
  for (Index k = 1; k < 3; ++k) ties.inputs[7].row(k) = ties.inputs[7].row(0);
  matches_composition<double>(ties, 1e-13);
  matches_composition<float>(ties, 2e-6);
  Tape<double> tt;
  std::vector<Var<double>> tv;
  for (const auto& m : ties.inputs) tv.push_back(tt.input(m));
  const RowMatrix<double> shared = ties.inputs[4].row(2) + ties.inputs[5].row(1) +
                                   ties.inputs[7].row(0) * ties.inputs[6].transpose();
  CHECK((fused<double>(ties, tv).value().row(1) - shared).norm() <= 1e-14 * shared.norm());
  finite_differences_agree(ties);
}

TEST_CASE("edge_attention gradients: central finite differences in double") {
  finite_differences_agree(small_problem(70));
  finite_differences_agree(make_problem(3, 4, 1, 2, 2, {2}, 80));  // a single edge
  finite_differences_agree(make_problem(4, 6, 3, 5, 2, {}, 90));   // no edge at all
}

TEST_CASE("edge_attention: the same values and gradients at 1, 2 and 3 intra-op threads, bit for bit") {
  // E x d above parallel::min_parallel_elements, so the forward pass and both backward passes are split.
  std::mt19937 g(7);
  std::vector<Index> dst;
  for (Index k = 0; k < 1500; ++k) dst.push_back(std::uniform_int_distribution<Index>(0, 299)(g));
  const Problem pr = make_problem(300, 64, 4, 200, 4, dst, 100);
  REQUIRE(static_cast<Index>(dst.size()) * pr.d >= parallel::min_parallel_elements);
  const auto run = [&](int threads) {
    parallel::IntraOpThreadsScope scope(threads);
    return values_and_grads<float>(pr, [](const Problem& q, const auto& v) { return fused<float>(q, v); });
  };
  const auto one = run(1);
  for (int threads : {2, 3}) {
    CAPTURE(threads);
    const auto many = run(threads);
    REQUIRE(one.size() == many.size());
    for (std::size_t m = 0; m < one.size(); ++m) {
      CAPTURE(m);
      CHECK(one[m] == many[m]);
    }
  }
  // At 2 threads (both backward passes split) it still equals the composition: ProgD's road GCN shape.
  std::vector<Index> road;
  for (Index k = 0; k < 300; ++k) road.push_back(std::uniform_int_distribution<Index>(0, 79)(g));
  for (Index i = 0; i < 80; ++i) road.push_back(i);
  const Problem gcn = make_problem(80, 256, 8, 120, 5, road, 31);
  REQUIRE(static_cast<Index>(road.size()) * gcn.d >= parallel::min_parallel_elements);
  parallel::IntraOpThreadsScope scope(2);
  matches_composition<double>(gcn, 1e-13);
  matches_composition<float>(gcn, 2e-6);
}

TEST_CASE("edge_attention rejects mismatched shapes and indices") {
  const Problem pr = small_problem(110);
  Tape<double> t;
  std::vector<Var<double>> v;
  for (const auto& m : pr.inputs) v.push_back(t.input(m));
  const auto call = [&](const Problem& q, Index heads) {
    return edge_attention<double>(v[0], {v[1], v[2], v[3]}, {v[4], v[5], v[6]}, {q.dst, q.sender, q.type, v[7]},
                                  heads, 1.0);
  };
  CHECK_THROWS_AS(call(pr, 3), Error);  // 3 heads do not divide 8 columns
  CHECK_THROWS_AS(call(pr, 0), Error);
  Problem bad = pr;
  bad.dst[0] = 5;  // outside the 5 destinations
  CHECK_THROWS_AS(call(bad, 2), Error);
  bad = pr;
  bad.sender[2] = 4;  // outside the 4 senders
  CHECK_THROWS_AS(call(bad, 2), Error);
  bad = pr;
  bad.type.pop_back();  // one entry short
  CHECK_THROWS_AS(call(bad, 2), Error);
  CHECK_THROWS_AS(edge_attention<double>(v[0], {v[1], v[2], v[6]}, {v[4], v[5], t.input(rnd(8, 2, 1))},
                                         {pr.dst, pr.sender, pr.type, v[7]}, 2, 1.0),
                  Error);  // position weight 8 x 2 for a geometry of 3 columns
}
