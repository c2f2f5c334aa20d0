#include <doctest/doctest.h>

#include "dyngraph/autodiff.hpp"
#include "dyngraph/mp.hpp"
#include "mp_fixtures.hpp"

using namespace dyngraph;
using mp::Aggregation;

namespace {

// 3 sources -> 3 destinations; destination 1 has no in-edge, destination 2 has a parallel edge from 0.
RelationStore<double> small_relation() {
  const std::vector<Index> src{2, 0, 1, 0, 0};
  const std::vector<Index> dst{0, 0, 2, 2, 2};
  return RelationStore<double>::from_edges(3, 3, src, dst);
}

RowMatrix<double> y_values() {
  RowMatrix<double> y(3, 2);
  y << 1.0, -4.0,  //
      2.0, 5.0,    //
      -3.0, 0.5;
  return y;
}

}  // namespace

TEST_CASE("aggregate_neighbors: sum, mean and max by hand, isolated destinations get 0") {
  const auto rel = small_relation();
  ad::Tape<double> tape;
  const auto y = tape.constant(y_values());
  const RowMatrix<double> sum = mp::aggregate_neighbors(y, rel, Aggregation::Sum).value();
  // d0 <- {2, 0}: (-3 + 1, 0.5 - 4); d2 <- {1, 0, 0}: (2 + 1 + 1, 5 - 4 - 4)
  CHECK(sum(0, 0) == -2.0);
  CHECK(sum(0, 1) == -3.5);
  CHECK(sum.row(1).isZero());
  CHECK(sum(2, 0) == 4.0);
  CHECK(sum(2, 1) == -3.0);
  const RowMatrix<double> mean = mp::aggregate_neighbors(y, rel, Aggregation::Mean).value();
  CHECK(mean(0, 1) == -1.75);
  CHECK(mean(2, 0) == doctest::Approx(4.0 / 3.0));
  CHECK(mean.row(1).isZero());
  const RowMatrix<double> mx = mp::aggregate_neighbors(y, rel, Aggregation::Max).value();
  CHECK(mx(0, 0) == 1.0);
  CHECK(mx(0, 1) == 0.5);
  CHECK(mx(2, 0) == 2.0);
  CHECK(mx(2, 1) == 5.0);
  CHECK(mx.row(1).isZero());
  CHECK_THROWS_AS(mp::aggregate_neighbors(y, rel, Aggregation::Softmax), Error);
  CHECK_THROWS_AS(mp::aggregate_neighbors(tape.constant(RowMatrix<double>::Zero(2, 2)), rel, Aggregation::Sum), Error);
}

TEST_CASE("aggregate_neighbors equals the plain gather + scatter path, values and gradients") {
  std::mt19937_64 rng(3);
  const auto rel = mp_test::random_edges<double>(7, 9, 30, rng, 4);
  const RowMatrix<double> yv = mp_test::random_matrix<double>(7, 5, rng);
  const RowMatrix<double> cot = mp_test::random_matrix<double>(9, 5, rng);
  for (Aggregation op : {Aggregation::Sum, Aggregation::Mean, Aggregation::Max}) {
    CAPTURE(mp::aggregation_name(op));
    ad::Tape<double> t1, t2;
    const auto y1 = t1.input(yv), y2 = t2.input(yv);
    const auto fused = mp::aggregate_neighbors(y1, rel, op);
    const auto gathered = ad::gather_rows(y2, rel.src());
    const auto plain = op == Aggregation::Sum    ? ad::scatter_add_rows(gathered, rel.dst(), 9)
                       : op == Aggregation::Mean ? ad::scatter_mean_rows(gathered, rel.dst(), 9)
                                                 : ad::scatter_max_rows(gathered, rel.dst(), 9);
    CHECK((fused.value() - plain.value()).cwiseAbs().maxCoeff() < 1e-14);
    t1.backward(fused, cot);
    t2.backward(plain, cot);
    CHECK((y1.grad() - y2.grad()).cwiseAbs().maxCoeff() < 1e-14);
  }
}

TEST_CASE("aggregate_neighbors passes check_gradients, including zero edges") {
  std::mt19937_64 rng(5);
  for (Index edges : {0, 1, 25}) {
    const auto rel = mp_test::random_edges<double>(6, 4, edges, rng);
    for (Aggregation op : {Aggregation::Sum, Aggregation::Mean, Aggregation::Max}) {
      CAPTURE(edges);
      CAPTURE(mp::aggregation_name(op));
      const auto r = ad::check_gradients(
          [&](ad::Tape<double>&, const std::vector<ad::Var<double>>& in) {
            return mp::aggregate_neighbors(in[0], rel, op);
          },
          {mp_test::random_matrix<double>(6, 3, rng)});
      CHECK_MESSAGE(r.ok, r.report);
    }
  }
}

TEST_CASE("pool_rows and unpool_rows: segment max / mean into groups and broadcast back") {
  ad::Tape<double> tape;
  RowMatrix<double> x(4, 2);
  x << 1, 8, 3, -2, 5, 6, 7, 0;
  const std::vector<Index> group{1, 0, 1, 1};  // group 2 is empty
  const auto xv = tape.input(x);
  const RowMatrix<double> mx = mp::pool_rows(xv, group, 3, mp::Pool::Max).value();
  CHECK(mx(0, 0) == 3);
  CHECK(mx(0, 1) == -2);
  CHECK(mx(1, 0) == 7);
  CHECK(mx(1, 1) == 8);
  CHECK(mx.row(2).isZero());
  const auto mean = mp::pool_rows(xv, group, 3, mp::Pool::Mean);
  CHECK(mean.value()(1, 0) == doctest::Approx(13.0 / 3));
  CHECK(mean.value()(1, 1) == doctest::Approx(14.0 / 3));
  const auto back = mp::unpool_rows(mean, group);
  REQUIRE(back.rows() == 4);
  CHECK(back.value().row(3) == mean.value().row(1));
  CHECK(back.value().row(1) == mean.value().row(0));
  const auto r = ad::check_gradients(
      [&](ad::Tape<double>&, const std::vector<ad::Var<double>>& in) {
        return mp::unpool_rows(mp::pool_rows(in[0], group, 3, mp::Pool::Max), group);
      },
      {x});
  CHECK_MESSAGE(r.ok, r.report);
}
