// Linked into every program of the project when its products go through OpenBLAS (DYNGRAPH_EIGEN_BLAS,
// cmake/dyngraphEigenBlas.cmake): OpenBLAS's pthread build splits each large product over a thread per core of its
// own, whatever the program's thread settings, so a program told to use T threads (progd --threads, the intra-op
// pool, DataParallel's workers) would run on every core. With one BLAS thread per caller, each of the program's
// threads computes its own products, as with Eigen's kernels. Set before main: OpenBLAS reads
// OPENBLAS_NUM_THREADS when it is loaded, before this runs, so the environment cannot undo it.
extern "C" void openblas_set_num_threads(int num_threads);

namespace {

const bool one_blas_thread_per_caller = [] {
  openblas_set_num_threads(1);
  return true;
}();

}  // namespace
