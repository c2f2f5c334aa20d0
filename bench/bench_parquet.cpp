// Reading the Argoverse 2 fixture: the scenario parquet (raw table and Scenario) and the static map JSON,
// plus decoding from memory and writing, to separate I/O from decoding.
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <benchmark/benchmark.h>

#include "dyngraph/forecast/av2.hpp"
#include "dyngraph/forecast/parquet.hpp"

namespace {

namespace pq = dyngraph::forecast::parquet;
namespace av2 = dyngraph::forecast::av2;

const std::filesystem::path fixture = std::filesystem::path(DYNGRAPH_DATA_DIR) / "av2/forecasting_scenarios" /
                                      "0a1e6f0a-1817-4a98-b02e-db8c9327d151";
const std::filesystem::path parquet_file = fixture / "scenario_0a1e6f0a-1817-4a98-b02e-db8c9327d151.parquet";
const std::filesystem::path map_file = fixture / "log_map_archive_0a1e6f0a-1817-4a98-b02e-db8c9327d151.json";

std::string file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void BM_ReadParquetTable(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(pq::read_parquet(parquet_file));
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(std::filesystem::file_size(parquet_file)));
}
BENCHMARK(BM_ReadParquetTable)->Unit(benchmark::kMicrosecond);

void BM_DecodeParquetFromMemory(benchmark::State& state) {
  const std::string bytes = file_bytes(parquet_file);
  for (auto _ : state) benchmark::DoNotOptimize(pq::read_parquet_bytes(bytes, "mem"));
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(bytes.size()));
}
BENCHMARK(BM_DecodeParquetFromMemory)->Unit(benchmark::kMicrosecond);

void BM_ReadAv2Scenario(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(av2::read_scenario(parquet_file));
}
BENCHMARK(BM_ReadAv2Scenario)->Unit(benchmark::kMicrosecond);

void BM_ReadAv2Map(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(av2::read_map(map_file));
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(std::filesystem::file_size(map_file)));
}
BENCHMARK(BM_ReadAv2Map)->Unit(benchmark::kMicrosecond);

void BM_WriteParquet(benchmark::State& state) {
  const pq::Table t = pq::read_parquet(parquet_file);
  pq::WriteOptions opt;
  opt.codec = static_cast<pq::Codec>(state.range(0));
  opt.dictionary = state.range(1) != 0;
  for (auto _ : state) benchmark::DoNotOptimize(pq::write_parquet_bytes(t, opt));
  state.SetLabel(pq::to_string(opt.codec) + (opt.dictionary ? " dictionary" : " plain"));
}
BENCHMARK(BM_WriteParquet)
    ->Args({static_cast<int>(pq::Codec::Snappy), 0})
    ->Args({static_cast<int>(pq::Codec::Zstd), 1})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
