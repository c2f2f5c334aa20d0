// Eigen's own float GEMM kernels against OpenBLAS's sgemm, at the shapes of ProgD's products (the interaction
// preset, d = 256: node terms and messages of 36 to 1,340 rows, a 512-wide product, and the backward's weight
// gradients with 400 to 1,340 rows as the inner dimension), one thread each. cmake/dyngraphEigenBlas.cmake compiles
// it with the project's ISA flags and runs it at configure time when DYNGRAPH_EIGEN_BLAS is AUTO.
//
// Each shape is timed in alternating rounds (Eigen, then OpenBLAS), keeping each side's best round, so that a
// burst of load on the machine hits both sides alike. Prints one line per shape and the geometric mean of the
// ratios Eigen time / OpenBLAS time; the last line is "ratio R". Exit status 0 when it ran (whatever it found),
// 1 when the two results disagree (a broken BLAS).
#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

extern "C" void sgemm_(const char* transa, const char* transb, const int* m, const int* n, const int* k,
                       const float* alpha, const float* a, const int* lda, const float* b, const int* ldb,
                       const float* beta, float* c, const int* ldc);
extern "C" void openblas_set_num_threads(int num_threads);

namespace {

using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct Shape {
  int rows, inner, cols;
  bool transposed_lhs;  // result = lhs^T rhs (a weight gradient) instead of lhs rhs^T (a layer's forward)
};

template <class F>
double seconds(F&& f) {
  const auto start = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

int main() {
  openblas_set_num_threads(1);
  const Shape shapes[] = {{36, 256, 256, false},   {400, 256, 256, false},  {1080, 256, 256, false},
                          {1340, 256, 256, false}, {1080, 256, 512, false}, {256, 400, 256, true},
                          {256, 1340, 256, true}};
  double log_ratio_sum = 0;
  int count = 0;
  for (const Shape& s : shapes) {
    // Row-major operands as the tape stores them. Forward: lhs rows x inner, rhs cols x inner. Weight gradient:
    // lhs inner x rows, rhs inner x cols.
    const Matrix lhs = s.transposed_lhs ? Matrix::Random(s.inner, s.rows) : Matrix::Random(s.rows, s.inner);
    const Matrix rhs = s.transposed_lhs ? Matrix::Random(s.inner, s.cols) : Matrix::Random(s.cols, s.inner);
    Matrix by_eigen(s.rows, s.cols), by_blas(s.rows, s.cols);
    const auto eigen_product = [&] {
      if (s.transposed_lhs) by_eigen.noalias() = lhs.transpose() * rhs;
      else by_eigen.noalias() = lhs * rhs.transpose();
    };
    // A row-major R x C matrix is a column-major C x R one, so the row-major result = A B^T is, column-major,
    // result^T = B A^T: sgemm with m = cols, n = rows.
    const auto blas_product = [&] {
      const float one = 1, zero = 0;
      const int m = s.cols, n = s.rows, k = s.inner, ldc = s.cols;
      if (s.transposed_lhs) {  // result^T = rhs^T lhs: column-major rhs is cols x inner, lhs is rows x inner
        sgemm_("N", "T", &m, &n, &k, &one, rhs.data(), &m, lhs.data(), &n, &zero, by_blas.data(), &ldc);
      } else {                 // result^T = rhs lhs^T: column-major rhs is inner x cols, lhs is inner x rows
        sgemm_("T", "N", &m, &n, &k, &one, rhs.data(), &k, lhs.data(), &k, &zero, by_blas.data(), &ldc);
      }
    };
    eigen_product();
    blas_product();
    const float scale = std::sqrt(static_cast<float>(s.inner));
    if (!((by_eigen - by_blas).cwiseAbs().maxCoeff() <= 1e-4f * scale)) {
      std::printf("the products disagree at %d x %d x %d\n", s.rows, s.inner, s.cols);
      return 1;
    }
    // About 50 ms of products per side and shape on a core of 50 GFLOP/s.
    const double flop = 2.0 * s.rows * s.inner * s.cols;
    const int repeats = std::max(1, static_cast<int>(2.5e9 / flop / 5));
    double best_eigen = 1e30, best_blas = 1e30;
    for (int round = 0; round < 5; ++round) {
      best_eigen = std::min(best_eigen, seconds([&] { for (int r = 0; r < repeats; ++r) eigen_product(); }));
      best_blas = std::min(best_blas, seconds([&] { for (int r = 0; r < repeats; ++r) blas_product(); }));
    }
    std::printf("%5d x %4d x %4d%s: Eigen %6.1f GFLOP/s, OpenBLAS %6.1f GFLOP/s\n", s.rows, s.inner, s.cols,
                s.transposed_lhs ? " (lhs transposed)" : "", flop * repeats / best_eigen * 1e-9,
                flop * repeats / best_blas * 1e-9);
    log_ratio_sum += std::log(best_eigen / best_blas);
    ++count;
  }
  std::printf("ratio %.3f\n", std::exp(log_ratio_sum / count));
  return 0;
}
