// Built when the project's products run on OpenBLAS (DYNGRAPH_EIGEN_BLAS): ctest runs it with
// OPENBLAS_NUM_THREADS=2, which OpenBLAS reads when it is loaded, so it passes only if the program's own setting
// (cmake/programs/openblas_one_thread.cpp, linked into every project program) left OpenBLAS one thread per caller.
// Exit status 0 when it did.
#include <cstdio>

extern "C" int openblas_get_num_threads();

int main() {
  const int threads = openblas_get_num_threads();
  if (threads != 1) {
    std::printf("OpenBLAS runs %d threads per product; the project's programs must give it one per caller\n", threads);
    return 1;
  }
  return 0;
}
