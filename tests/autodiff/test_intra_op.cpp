// Intra-op threading (parallel/intra_op.hpp): the partition parallel_ranges hands out, parallel_tasks,
// SingleThreadedScope, errors, and that every threaded operation gives bit-identical values and gradients at 1, 2
// and 3 threads, at ProgD's shapes and at odd ones; the threaded backward of the gathers and scatters agrees with
// central finite differences at 2 threads; DataParallel's gradients do not depend on the intra-op thread count
// either.
#include <doctest/doctest.h>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <random>
#include <set>
#include <span>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

#include "dyngraph/autodiff.hpp"
#include "dyngraph/parallel.hpp"

using namespace dyngraph;
using namespace dyngraph::ad;

namespace {

template <class Scalar>
RowMatrix<Scalar> random_matrix(Index r, Index c, unsigned seed) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  RowMatrix<Scalar> m(r, c);
  for (Index k = 0; k < m.size(); ++k) m.data()[k] = static_cast<Scalar>(u(g));
  return m;
}

std::vector<Index> random_index(Index n, Index bound, unsigned seed) {
  std::mt19937 g(seed);
  std::uniform_int_distribution<Index> u(0, bound - 1);
  std::vector<Index> v(static_cast<std::size_t>(n));
  for (Index& i : v) i = u(g);
  return v;
}

// Records op(tape, inputs) and backpropagates a fixed random cotangent: returns the output's value followed by
// the gradient of every input.
template <class Scalar, class Op>
std::vector<RowMatrix<Scalar>> values_and_grads(const std::vector<RowMatrix<Scalar>>& inputs, const Op& op) {
  Tape<Scalar> tape;
  std::vector<Var<Scalar>> vars;
  for (const auto& m : inputs) vars.push_back(tape.input(m));
  const Var<Scalar> y = op(vars);
  std::vector<RowMatrix<Scalar>> out{y.value()};
  tape.backward(y, random_matrix<Scalar>(y.rows(), y.cols(), 99));
  for (const auto& v : vars) out.push_back(v.grad());
  return out;
}

// The op's values and gradients at 2 and 3 intra-op threads equal those at 1, bit for bit.
template <class Scalar, class Op>
void same_at_every_thread_count(const std::vector<RowMatrix<Scalar>>& inputs, const Op& op) {
  const auto one = values_and_grads<Scalar>(inputs, op);
  for (int threads : {2, 3}) {
    CAPTURE(threads);
    parallel::IntraOpThreadsScope scope(threads);
    const auto many = values_and_grads<Scalar>(inputs, op);
    REQUIRE(many.size() == one.size());
    for (std::size_t i = 0; i < one.size(); ++i) {
      CAPTURE(i);
      CHECK(many[i].rows() == one[i].rows());
      CHECK(many[i].cols() == one[i].cols());
      CHECK((many[i].array() == one[i].array()).all());
    }
  }
}

template <class Scalar>
void products_match(Index rows, Index in, Index out) {
  CAPTURE(rows);
  CAPTURE(in);
  CAPTURE(out);
  const auto x = random_matrix<Scalar>(rows, in, 1), w = random_matrix<Scalar>(out, in, 2),
             b = random_matrix<Scalar>(1, out, 3), wt = random_matrix<Scalar>(in, out, 4);
  using Vs = std::vector<Var<Scalar>>;
  same_at_every_thread_count<Scalar>({x, w, b}, [](const Vs& v) { return linear(v[0], v[1], v[2]); });
  same_at_every_thread_count<Scalar>({x, w, b}, [](const Vs& v) { return linear_relu(v[0], v[1], v[2]); });
  same_at_every_thread_count<Scalar>({x, w}, [](const Vs& v) { return matmul_nt(v[0], v[1]); });
  same_at_every_thread_count<Scalar>({x, wt}, [](const Vs& v) { return matmul(v[0], v[1]); });
}

}  // namespace

TEST_CASE("parallel_ranges: consecutive ranges at multiples of the granule, one per thread, or one range") {
  auto ranges_of = [](Index n, Index granule, bool worthwhile) {
    std::mutex m;
    std::vector<std::pair<Index, Index>> ranges;
    std::set<std::thread::id> threads;
    parallel::parallel_ranges(n, granule, worthwhile, [&](Index b, Index e) {
      std::lock_guard<std::mutex> lock(m);
      ranges.emplace_back(b, e);
      threads.insert(std::this_thread::get_id());
    });
    std::sort(ranges.begin(), ranges.end());
    return std::make_pair(ranges, threads.size());
  };
  using R = std::vector<std::pair<Index, Index>>;
  CHECK(parallel::intra_op_threads() == 1);
  CHECK(ranges_of(400, 48, true).first == R{{0, 400}});
  {
    parallel::IntraOpThreadsScope scope(2);
    CHECK(parallel::intra_op_threads() == 2);
    // 400 / 2 = 200 rounds to 192 (4 x 48).
    CHECK(ranges_of(400, 48, true).first == R{{0, 192}, {192, 400}});
    CHECK(ranges_of(400, 48, false).first == R{{0, 400}});
    CHECK(ranges_of(95, 48, true).first == R{{0, 95}});  // fewer than two granules: no split
    CHECK(ranges_of(96, 48, true).first == R{{0, 48}, {48, 96}});
    CHECK(ranges_of(0, 1, true).first == R{{0, 0}});
    {
      parallel::SingleThreadedScope single;
      const auto [ranges, threads] = ranges_of(400, 48, true);
      CHECK(ranges == R{{0, 400}});
      CHECK(threads == 1);
    }
  }
  {
    parallel::IntraOpThreadsScope scope(3);
    CHECK(ranges_of(1000, 1, true).first == R{{0, 333}, {333, 666}, {666, 1000}});
    CHECK(ranges_of(100, 48, true).first == R{{0, 48}, {48, 100}});  // at most n / granule parts
  }
  CHECK(parallel::intra_op_threads() == 1);
}

TEST_CASE("parallel_ranges runs the parts on the pool's threads and rethrows a part's exception") {
  parallel::IntraOpThreadsScope scope(2);
  // Part 0 waits until part 1 has started: it can only finish if the two parts run concurrently.
  std::atomic<bool> second_started{false};
  std::set<std::thread::id> threads;
  std::mutex m;
  parallel::parallel_ranges(2, 1, true, [&](Index b, Index) {
    {
      std::lock_guard<std::mutex> lock(m);
      threads.insert(std::this_thread::get_id());
    }
    if (b == 1) second_started = true;
    while (!second_started) std::this_thread::yield();
  });
  CHECK(threads.size() == 2);
  CHECK_THROWS_AS(parallel::parallel_ranges(2, 1, true,
                                            [](Index b, Index) {
                                              if (b == 1) throw std::runtime_error("part 1");
                                            }),
                  std::runtime_error);
  // The pool still works after an exception.
  std::atomic<int> parts{0};
  parallel::parallel_ranges(2, 1, true, [&](Index, Index) { ++parts; });
  CHECK(parts == 2);
  CHECK_THROWS_AS(parallel::set_intra_op_threads(0), Error);
}

TEST_CASE("parallel_tasks: concurrent tasks, each on one thread, or one after the other") {
  std::mutex m;
  std::set<std::thread::id> threads;
  std::vector<Index> order;
  std::vector<std::pair<Index, Index>> nested;  // the ranges parallel_ranges handed out inside the tasks
  const auto task = [&](Index i) {
    {
      std::lock_guard<std::mutex> lock(m);
      threads.insert(std::this_thread::get_id());
      order.push_back(i);
    }
    parallel::parallel_ranges(400, 48, true, [&](Index b, Index e) {
      std::lock_guard<std::mutex> lock(m);
      nested.emplace_back(b, e);
    });
  };
  using R = std::vector<std::pair<Index, Index>>;
  const auto run = [&](Index n, bool worthwhile) {
    threads.clear();
    order.clear();
    nested.clear();
    parallel::parallel_tasks(n, worthwhile, task);
    // The threads record their tasks and ranges in whatever order they get to the lock.
    std::sort(order.begin(), order.end());
    std::sort(nested.begin(), nested.end());
  };
  run(2, true);  // one thread: in order, and each task free to split (but there is no second thread)
  CHECK(order == std::vector<Index>{0, 1});
  CHECK(threads.size() == 1);
  {
    parallel::IntraOpThreadsScope scope(2);
    // Task 0 waits until task 1 has started: it can only finish if the two run concurrently.
    std::atomic<bool> second_started{false};
    parallel::parallel_tasks(2, true, [&](Index i) {
      if (i == 1) second_started = true;
      while (!second_started) std::this_thread::yield();
    });
    run(2, true);
    CHECK(order == std::vector<Index>{0, 1});
    CHECK(nested == R{{0, 400}, {0, 400}});  // inside a task, on its thread alone
    run(2, false);
    CHECK(threads.size() == 1);
    CHECK(nested == R{{0, 192}, {0, 192}, {192, 400}, {192, 400}});  // one after the other, each split
    run(5, true);
    CHECK(order == std::vector<Index>{0, 1, 2, 3, 4});
    CHECK(nested.size() == 5);
    CHECK_THROWS_AS(parallel::parallel_tasks(2, true,
                                             [](Index i) {
                                               if (i == 1) throw std::runtime_error("task 1");
                                             }),
                    std::runtime_error);
  }
}

TEST_CASE("IntraOpThreadsScope sets the thread count for its lifetime and restores the one before it") {
  REQUIRE(parallel::intra_op_threads() == 1);
  {
    parallel::IntraOpThreadsScope outer(2);
    CHECK(parallel::intra_op_threads() == 2);
    {
      parallel::IntraOpThreadsScope inner(3);
      CHECK(parallel::intra_op_threads() == 3);
    }
    CHECK(parallel::intra_op_threads() == 2);
  }
  CHECK(parallel::intra_op_threads() == 1);
  CHECK_THROWS_AS(parallel::IntraOpThreadsScope(0), Error);
  CHECK(parallel::intra_op_threads() == 1);
}

TEST_CASE("threaded products equal one thread bit for bit, forward and backward, at ProgD's shapes and odd ones") {
  // ProgD (interaction preset, paper-sized scene): decoder rows, agent steps, lane nodes, temporal tokens and
  // edges at d = 256, the temporal lift (36 x 256 -> 7680) and a 512-wide layer; then sizes that are not
  // multiples of the granule or of any register block.
  for (auto [rows, in, out] : std::vector<std::tuple<Index, Index, Index>>{
           {36, 256, 256}, {150, 256, 256}, {400, 256, 256}, {1080, 256, 512}, {1340, 256, 256}, {36, 256, 7680},
           {97, 300, 131}, {1001, 77, 250}, {3, 500, 2000}, {2000, 1, 7}})
    products_match<float>(rows, in, out);
  products_match<double>(401, 130, 257);
}

TEST_CASE("threaded row loops (gather_add_rows, relu_gather_add_rows, add_n, masked_add_n, layer_norm, gather_rows, "
          "scatter_max_rows) equal one thread") {
  const Index nodes = 400, edges = 1340, d = 256;
  using M = RowMatrix<float>;
  using Vs = std::vector<Var<float>>;
  const M a = random_matrix<float>(nodes, d, 5), b = random_matrix<float>(nodes, d, 6),
          c = random_matrix<float>(edges, d, 7), g = random_matrix<float>(1, d, 8), beta = random_matrix<float>(1, d, 9);
  const std::vector<Index> ia = random_index(edges, nodes, 10), ib = random_index(edges, nodes, 11);
  same_at_every_thread_count<float>({a, b}, [&](const Vs& v) { return gather_add_rows(v[0], ia, v[1], ib); });
  same_at_every_thread_count<float>({a, b, c},
                                    [&](const Vs& v) { return relu_gather_add_rows(v[0], ia, v[1], ib, v[2]); });
  same_at_every_thread_count<float>({a, b, a}, [](const Vs& v) { return add_n<float>(v); });
  RowMatrix<float> mask(nodes, 1);
  for (Index i = 0; i < nodes; ++i) mask(i, 0) = i % 3 == 0 ? 0.0f : 1.0f;
  const std::vector<const RowMatrix<float>*> masks = {nullptr, &mask, &mask};
  same_at_every_thread_count<float>({a, b, a}, [&](const Vs& v) {
    return masked_add_n<float>(v, std::span<const RowMatrix<float>* const>(masks));
  });
  same_at_every_thread_count<float>({c, g, beta}, [](const Vs& v) { return layer_norm(v[0], v[1], v[2]); });
  same_at_every_thread_count<float>(
      {a, b, c}, [&](const Vs& v) { return relu_gather_add_blocks(v[0], 0, ia, v[1], 0, ib, v[2]); });
  same_at_every_thread_count<float>({a}, [&](const Vs& v) { return gather_rows(v[0], ia); });
  // scatter_max_rows splits by columns; ia leaves some of the 400 segments empty. Ties: rows 0 and 1 of c equal.
  M tied = c;
  tied.row(1) = tied.row(0);
  std::vector<Index> seg = ia;
  seg[1] = seg[0];
  same_at_every_thread_count<float>({tied}, [&](const Vs& v) { return scatter_max_rows(v[0], seg, nodes); });
  // Without a gradient (no arg-max kept) too.
  const auto no_grad_max = [&](int threads) {
    parallel::IntraOpThreadsScope scope(threads);
    Tape<float> tape;
    NoGradGuard<float> guard(tape);
    return M(scatter_max_rows(tape.input(tied), seg, nodes).value());
  };
  const M one = no_grad_max(1);
  CHECK((no_grad_max(2).array() == one.array()).all());
  CHECK((no_grad_max(3).array() == one.array()).all());
}

TEST_CASE("threaded gather and scatter backward (by columns, by rows) and scatter_add_rows equal one thread") {
  // ProgD's lane -> agent candidate edges at d = 256; the message rows of a HeteroConv relation whose receiver
  // and sender columns are blocks of one matrix (disjoint: split; overlapping: one thread, same result).
  const Index nodes = 400, edges = 1340, d = 256;
  using M = RowMatrix<float>;
  using Vs = std::vector<Var<float>>;
  const M src = random_matrix<float>(edges, d, 30), wide = random_matrix<float>(nodes, 3 * d, 31),
          c = random_matrix<float>(edges, d, 32);
  const std::vector<Index> ia = random_index(edges, nodes, 33), ib = random_index(edges, nodes, 34);
  REQUIRE(edges * d >= parallel::min_parallel_elements);  // large enough to be split
  same_at_every_thread_count<float>({src}, [&](const Vs& v) { return scatter_add_rows(v[0], ia, nodes); });
  same_at_every_thread_count<float>({src}, [&](const Vs& v) { return scatter_mean_rows(v[0], ia, nodes); });
  for (Index b_col : {Index(0), d, Index(100), 2 * d}) {
    CAPTURE(b_col);
    same_at_every_thread_count<float>(
        {wide, c}, [&](const Vs& v) { return relu_gather_add_blocks(v[0], 0, ia, v[0], b_col, ib, v[1]); });
  }
  // The same rows gathered as a and as b (each gradient entry receives a's edges, then b's).
  same_at_every_thread_count<float>({src.topRows(nodes)},
                                    [&](const Vs& v) { return gather_add_rows(v[0], ia, v[0], ib); });
}

TEST_CASE("threaded gather and scatter backward agree with finite differences at 2 threads") {
  // Few source rows, many edges: every source row receives about 85 edge rows, the split is taken (256 x 256
  // entries), and checking the few inputs stays cheap. The scatters take mul(gathered rows, r), r fixed and
  // random, so no two rows of a segment tie.
  const Index rows = 3, edges = 256, d = 256, segments = 40;
  REQUIRE(edges * d >= parallel::min_parallel_elements);
  const std::vector<Index> ia = random_index(edges, rows, 40), ib = random_index(edges, rows, 41),
                           seg = random_index(edges, segments, 42);
  const RowMatrix<double> a = random_matrix<double>(rows, d, 43), b = random_matrix<double>(rows, d, 44),
                          wide = random_matrix<double>(rows, 2 * d, 45), c = random_matrix<double>(edges, d, 46),
                          r = random_matrix<double>(edges, d, 47);
  using Vs = std::vector<Var<double>>;
  parallel::IntraOpThreadsScope scope(2);
  const auto agrees = [](const std::vector<RowMatrix<double>>& inputs, auto f) {
    const GradCheckResult result = check_gradients([&](Tape<double>&, const Vs& v) { return f(v); }, inputs);
    CHECK_MESSAGE(result.ok, result.report);
  };
  agrees({a}, [&](const Vs& v) { return gather_rows(v[0], ia); });
  agrees({a, b}, [&](const Vs& v) { return gather_add_rows(v[0], ia, v[1], ib); });
  agrees({a, b}, [&](const Vs& v) { return relu_gather_add_rows(v[0], ia, v[1], ib, v[0].tape->constant(c)); });
  agrees({wide}, [&](const Vs& v) { return relu_gather_add_blocks(v[0], 0, ia, v[0], d, ib, v[0].tape->constant(c)); });
  const auto spread = [&](const Vs& v) { return mul(gather_rows(v[0], ia), v[0].tape->constant(r)); };
  agrees({a}, [&](const Vs& v) { return scatter_add_rows(spread(v), seg, segments); });
  agrees({a}, [&](const Vs& v) { return scatter_mean_rows(spread(v), seg, segments); });
  // scatter_max_rows' backward is split by segments: many enough of them here.
  const Index many = 300;
  REQUIRE(many * d >= parallel::min_parallel_elements);
  const std::vector<Index> many_seg = random_index(edges, many, 48);
  agrees({a}, [&](const Vs& v) { return scatter_max_rows(spread(v), many_seg, many); });
}

TEST_CASE("threaded linear_blocks equals one thread: split by rows (400 lane nodes) and by blocks (15 agents)") {
  using M = RowMatrix<float>;
  using Vs = std::vector<Var<float>>;
  const Index d = 256;
  const M w = random_matrix<float>(d, 2 * d + 3, 20), self = random_matrix<float>(d, d, 21),
          bias = random_matrix<float>(1, d, 22);
  const auto blocks = [](const Vs& v) {
    // The self MLP's first layer and a message layer's receiver and sender columns, as in HeteroConv.
    const std::vector<WeightBlock<float>> b{{v[1], 0, v[2], true}, {v[3], 0}, {v[3], 256}};
    return linear_blocks(v[0], std::span<const WeightBlock<float>>(b));
  };
  for (Index rows : {Index(400), Index(15), Index(97)}) {
    CAPTURE(rows);
    same_at_every_thread_count<float>({random_matrix<float>(rows, d, 23), self, bias, w}, blocks);
  }
}

TEST_CASE("products whose two operands share one gradient (a times a) equal one thread and the formula") {
  // The two gradient products then add into the same matrix: one after the other, never as concurrent tasks.
  using Vs = std::vector<Var<float>>;
  for (Index n : {Index(36), Index(400)}) {
    CAPTURE(n);
    const auto a = random_matrix<float>(n, n, 60), b = random_matrix<float>(1, n, 61);
    same_at_every_thread_count<float>({a}, [](const Vs& v) { return matmul(v[0], v[0]); });
    same_at_every_thread_count<float>({a}, [](const Vs& v) { return matmul_nt(v[0], v[0]); });
    same_at_every_thread_count<float>({a, b}, [](const Vs& v) { return linear_relu(v[0], v[0], v[1]); });
    same_at_every_thread_count<float>({a}, [](const Vs& v) {
      const std::vector<WeightBlock<float>> blocks{{v[0], 0}};
      return linear_blocks(v[0], std::span<const WeightBlock<float>>(blocks));
    });
  }
  // d<c, a a>/da = c a^T + a^T c, both terms.
  parallel::IntraOpThreadsScope scope(2);
  const Index n = 100;
  REQUIRE(2.0 * 2.0 * n * n * n >= parallel::min_parallel_flops);  // the two products would be worth tasks
  const auto a = random_matrix<double>(n, n, 62), c = random_matrix<double>(n, n, 63);
  Tape<double> tape;
  const Var<double> va = tape.input(a);
  tape.backward(matmul(va, va), c);
  const RowMatrix<double> expected = c * a.transpose() + a.transpose() * c;
  CHECK((va.grad() - expected).cwiseAbs().maxCoeff() <= 1e-12 * expected.cwiseAbs().maxCoeff());
}

TEST_CASE("parameter gradients (added into Parameter::grad during the sweep) equal one thread and the tape's own") {
  // linear_relu, linear_blocks and matmul on parameter leaves: after a flushing backward Parameter::grad holds,
  // bit for bit, what a non-flushing backward leaves on the tape (from zero gradients), at 1, 2 and 3 threads.
  const Index d = 256;
  const auto x = random_matrix<float>(36, d, 70), cot = random_matrix<float>(36, d, 71);
  const auto grads = [&](bool flush) {
    ParameterStore<float> store;
    Parameter<float>& w = store.add("w", random_matrix<float>(d, 2 * d, 72));
    Parameter<float>& b = store.add("b", random_matrix<float>(1, d, 73));
    Parameter<float>& u = store.add("u", random_matrix<float>(d, d, 74));
    Tape<float> tape;
    const Var<float> h = linear_relu(tape.constant_ref(x), tape.param(u), tape.param(b));
    const std::vector<WeightBlock<float>> blocks{{tape.param(w), 0, tape.param(b), true}, {tape.param(w), d}};
    const Var<float> y = linear_blocks(h, std::span<const WeightBlock<float>>(blocks));
    const Var<float> z = matmul(slice_cols(y, 0, d), tape.param(u));
    tape.backward(z, cot, BackwardOptions{.flush_parameter_grads = flush});
    std::vector<RowMatrix<float>> out(3);  // in registration order
    if (flush)
      for (const auto& p : store) out[static_cast<std::size_t>(p.index)] = p.grad;
    else
      for (const auto& [p, g] : tape.parameter_grads()) out[static_cast<std::size_t>(p->index)] = *g;
    return out;
  };
  const auto on_tape = grads(false);
  for (const auto& g : on_tape) REQUIRE(g.size() > 0);
  for (int threads : {1, 2, 3}) {
    CAPTURE(threads);
    parallel::IntraOpThreadsScope scope(threads);
    const auto flushed = grads(true);
    for (std::size_t i = 0; i < on_tape.size(); ++i) {
      CAPTURE(i);
      CHECK((flushed[i].array() == on_tape[i].array()).all());
    }
  }
}

TEST_CASE("DataParallel's gradients do not depend on the intra-op thread count") {
  auto gradients = [](int data_threads) {
    ParameterStore<float> store;
    Parameter<float>& w = store.add("w", random_matrix<float>(256, 256, 12));
    const RowMatrix<float> x = random_matrix<float>(400, 256, 13);
    parallel::DataParallel<float> dp(data_threads);
    const double loss = dp.run(store, 4, [&](Tape<float>& tape, Index sample) {
      const Var<float> h = linear_relu(tape.constant_ref(x), tape.param(w), tape.constant(random_matrix<float>(1, 256, 20 + static_cast<unsigned>(sample))));
      return sum(mul(h, h));
    });
    return std::make_pair(loss, RowMatrix<float>(w.grad));
  };
  for (int data_threads : {1, 2}) {
    CAPTURE(data_threads);
    const auto one = gradients(data_threads);
    parallel::IntraOpThreadsScope scope(2);
    const auto two = gradients(data_threads);
    CHECK(two.first == one.first);
    CHECK((two.second.array() == one.second.array()).all());
  }
}
