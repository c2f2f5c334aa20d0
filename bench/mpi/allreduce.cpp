// The time of one gradient allreduce (distributed::MpiCommunicator::sum, the rank-order bucketed sum train::fit
// uses) beside MPI_Allreduce of the same floats, for each element count on the command line. Run under mpirun
// (bench/mpi/scaling.sh); rank 0 prints one JSON line per count and bucket size: median and min of 30 timed calls
// after 5 warm-up calls, each call started together on all ranks (MPI_Barrier).
//   mpirun -np 2 bench_mpi_allreduce COUNT...
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "dyngraph/distributed.hpp"

namespace {

template <class F>
std::vector<double> time_calls(F&& f) {
  std::vector<double> ms;
  for (int i = 0; i < 35; ++i) {
    MPI_Barrier(MPI_COMM_WORLD);
    const auto start = std::chrono::steady_clock::now();
    f();
    const double t = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (i >= 5) ms.push_back(t);
  }
  std::sort(ms.begin(), ms.end());
  return ms;
}

void report(int ranks, long long count, const char* what, long long bucket_bytes, const std::vector<double>& ms) {
  std::printf("{\"ranks\": %d, \"floats\": %lld, \"MB\": %.3f, \"method\": \"%s\", \"bucket_bytes\": %lld, "
              "\"median_ms\": %.4f, \"min_ms\": %.4f}\n",
              ranks, count, static_cast<double>(count) * 4e-6, what, bucket_bytes, ms[ms.size() / 2], ms.front());
}

}  // namespace

int main(int argc, char** argv) {
  dyngraph::distributed::MpiSession session(&argc, &argv);
  for (int a = 1; a < argc; ++a) {
    const long long count = std::stoll(argv[a]);
    std::vector<float> values(static_cast<std::size_t>(count), 1.0f / static_cast<float>(session.rank() + 1));
    for (const long long bucket : {256LL << 10, 4LL << 20, 1LL << 40}) {
      dyngraph::distributed::MpiCommunicator comm(MPI_COMM_WORLD, {.bucket_bytes = static_cast<std::size_t>(bucket)});
      const auto ms = time_calls([&] { comm.sum(values); });
      if (session.rank() == 0) report(session.size(), count, "rank-order", bucket, ms);
    }
    const auto ms = time_calls([&] {
      MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(count), MPI_FLOAT, MPI_SUM, MPI_COMM_WORLD);
    });
    if (session.rank() == 0) report(session.size(), count, "MPI_Allreduce", 0, ms);
  }
  return 0;
}
