// Synthetic traffic generation speed: four-second INTERACTION cases per second of CPU, per map kind and over
// all kinds (map construction excluded: a map is built once per data set), and the cost of writing them as a
// challenge CSV. Target: at least 1000 cases per second on one core.
#include <benchmark/benchmark.h>

#include "dyngraph/forecast/interaction/challenge_csv.hpp"
#include "dyngraph/forecast/synthetic.hpp"

namespace {

using namespace dyngraph;
using namespace dyngraph::forecast;
using namespace dyngraph::forecast::synthetic;

constexpr Index kCases = 500;

void BM_GenerateCases(benchmark::State& state) {
  const auto kind = static_cast<MapKind>(state.range(0));
  const RoadNetwork net = make_map(kind);
  std::uint64_t seed = 1;
  Index agents = 0;
  for (auto _ : state) {
    const auto cases = generate_cases(net, nullptr, seed++, kCases, default_case_options(kind));
    for (const Scenario& sc : cases) agents += sc.num_agents();
    benchmark::DoNotOptimize(cases.data());
  }
  state.SetLabel(std::string(kind_name(kind)));
  state.counters["cases/s"] = benchmark::Counter(static_cast<double>(kCases) * static_cast<double>(state.iterations()),
                                                 benchmark::Counter::kIsRate);
  state.counters["agents/case"] =
      static_cast<double>(agents) / (static_cast<double>(kCases) * static_cast<double>(state.iterations()));
}
BENCHMARK(BM_GenerateCases)->DenseRange(0, 4)->Unit(benchmark::kMillisecond);

/// All five kinds, kCases / 5 each: the mix `progd generate` writes.
void BM_GenerateMix(benchmark::State& state) {
  std::vector<RoadNetwork> nets;
  for (MapKind k : kAllMapKinds) nets.push_back(make_map(k));
  std::uint64_t seed = 1;
  for (auto _ : state) {
    for (std::size_t k = 0; k < nets.size(); ++k) {
      const auto cases = generate_cases(nets[k], nullptr, seed, kCases / 5, default_case_options(kAllMapKinds[k]));
      benchmark::DoNotOptimize(cases.data());
    }
    ++seed;
  }
  state.counters["cases/s"] = benchmark::Counter(static_cast<double>(kCases) * static_cast<double>(state.iterations()),
                                                 benchmark::Counter::kIsRate);
}
BENCHMARK(BM_GenerateMix)->Unit(benchmark::kMillisecond);

/// Formatting the cases as a challenge CSV (the writer, without the disk).
void BM_FormatCases(benchmark::State& state) {
  const RoadNetwork net = make_map(MapKind::Intersection);
  const auto cases = generate_cases(net, nullptr, 1, kCases, default_case_options(MapKind::Intersection));
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string csv = interaction::format_challenge_csv(cases, interaction::ChallengeKind::TrainVal);
    bytes += csv.size();
    benchmark::DoNotOptimize(csv.data());
  }
  state.counters["cases/s"] = benchmark::Counter(static_cast<double>(kCases) * static_cast<double>(state.iterations()),
                                                 benchmark::Counter::kIsRate);
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
}
BENCHMARK(BM_FormatCases)->Unit(benchmark::kMillisecond);

}  // namespace
