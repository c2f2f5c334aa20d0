// Parquet reader against hostile files made from good ones: memory bounded by the file (a claimed row count
// is refused before anything is allocated for it, measured with a counting operator new), pages consumed
// exactly (a flipped OPTIONAL -> REQUIRED no longer reads definition levels as doubles), enum fields
// validated, index pages and pages past num_rows refused.
#include <malloc.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <string>

#include <doctest/doctest.h>

#include "parquet_support.hpp"

namespace pq = dyngraph::forecast::parquet;
using dyngraph::InputError;
using dyngraph::testing::with_footer;

namespace {

std::atomic<std::size_t> live_bytes{0}, peak_bytes{0};

}  // namespace

// Counting allocator for this test binary: the peak of live heap bytes, so a test can assert that a reader
// refused a file before allocating what the file claims.
void* operator new(std::size_t n) {
  void* p = std::malloc(n == 0 ? 1 : n);
  if (!p) throw std::bad_alloc();
  const std::size_t now = live_bytes += malloc_usable_size(p);
  std::size_t peak = peak_bytes.load();
  while (now > peak && !peak_bytes.compare_exchange_weak(peak, now)) {
  }
  return p;
}
void operator delete(void* p) noexcept {
  if (!p) return;
  live_bytes -= malloc_usable_size(p);
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept { operator delete(p); }

namespace {

/// Peak heap bytes allocated (above the level at the start) while `f` runs.
template <class F>
std::size_t peak_allocation(F&& f) {
  const std::size_t base = live_bytes.load();
  peak_bytes = base;
  f();
  return peak_bytes.load() - base;
}

InputError read_error(const std::string& bytes, const pq::ReadOptions& options = {}) {
  try {
    pq::read_parquet_bytes(bytes, "hostile.parquet", options);
  } catch (const InputError& e) {
    return e;
  }
  FAIL("read_parquet_bytes accepted the file");
  throw;
}

std::string nullable_doubles(dyngraph::Index rows, dyngraph::Index page_rows) {
  std::vector<double> x;
  std::vector<std::uint8_t> valid;
  for (dyngraph::Index i = 0; i < rows; ++i) {
    x.push_back(0.25 * static_cast<double>(i));
    valid.push_back(i % 3 != 0);
  }
  pq::Table t;
  t.num_rows = rows;
  t.columns.push_back(pq::make_column("x", pq::PhysicalType::Double, x, valid));
  pq::WriteOptions opt;
  opt.codec = pq::Codec::Uncompressed;
  opt.page_rows = page_rows;
  return pq::write_parquet_bytes(t, opt);
}

}  // namespace

TEST_CASE("a claimed row count beyond what the file's bytes can back is refused before allocating it") {
  const std::string real = dyngraph::testing::read_bytes(dyngraph::testing::av2_scenario_parquet());
  const std::int64_t claimed = std::int64_t{1} << 27;
  const std::string hostile = with_footer(real, [&](pq::FileMetaData& m) {
    m.num_rows = claimed;
    m.row_groups[0].num_rows = claimed;
    for (pq::ColumnChunk& c : m.row_groups[0].columns) c.meta_data->num_values = claimed;
  });
  std::string problem;
  const std::size_t peak = peak_allocation([&] { problem = read_error(hostile).problem(); });
  CHECK(problem.find("134217728 rows x 18 columns exceed the") != std::string::npos);
  CHECK(problem.find("ReadOptions::max_cells_per_byte 64") != std::string::npos);
  // The footer and a copy of it, nothing sized by the claim (2^27 rows would be >= 128 MiB per column).
  CHECK(peak < 4 * real.size() + (std::size_t{1} << 20));
  // The limit is a documented option: a caller who trusts the file can raise it.
  pq::ReadOptions trusting;
  trusting.max_cells_per_byte = std::int64_t{1} << 20;
  CHECK(read_error(hostile, trusting).problem().find("column chunk ends after 2434 of 134217728 values") !=
        std::string::npos);
}

TEST_CASE("one flipped byte turning an OPTIONAL column REQUIRED is refused, not read as doubles") {
  const std::string real = dyngraph::testing::read_bytes(dyngraph::testing::av2_scenario_parquet());
  const pq::FileMetaData meta = pq::read_parquet_metadata(real, "real");
  std::size_t leaf = 0;
  while (meta.schema[leaf + 1].name != "position_x") ++leaf;
  const std::string flipped =
      with_footer(real, [&](pq::FileMetaData& m) { m.schema[leaf + 1].repetition = pq::Repetition::Required; });
  const InputError e = read_error(flipped);
  CHECK(e.field() == "column 'position_x'");
  CHECK(e.problem().find("PLAIN values: 15 bytes left unused") != std::string::npos);
  CHECK(e.byte_offset().has_value());
}

TEST_CASE("enum fields outside their defined values are refused") {
  const std::string good = nullable_doubles(40, 40);
  for (const std::int32_t bad : {-1, 3, 2147483647}) {
    CAPTURE(bad);
    const InputError e = read_error(
        with_footer(good, [&](pq::FileMetaData& m) { m.schema[1].repetition = static_cast<pq::Repetition>(bad); }));
    CHECK(e.field() == "SchemaElement.repetition_type");
    CHECK(e.problem() == std::to_string(bad) + " is not a defined value (0..2)");
  }
  const InputError codec = read_error(
      with_footer(good, [](pq::FileMetaData& m) { m.row_groups[0].columns[0].meta_data->codec = static_cast<pq::Codec>(99); }));
  CHECK(codec.field() == "ColumnMetaData.codec");
  const InputError type = read_error(
      with_footer(good, [](pq::FileMetaData& m) { m.schema[1].type = static_cast<pq::PhysicalType>(8); }));
  CHECK(type.field() == "SchemaElement.type");
}

TEST_CASE("index pages and pages past num_rows are refused, not skipped") {
  const std::string good = nullable_doubles(40, 8);  // five pages of 8 rows
  auto [h, len] = dyngraph::testing::page_header_at(good, 4);
  REQUIRE(h.type == pq::PageType::DataPage);
  h.type = pq::PageType::IndexPage;
  const InputError index = read_error(dyngraph::testing::with_page_header(good, 4, h));
  CHECK(index.field() == "column 'x'");
  CHECK(index.problem().find("(INDEX_PAGE) inside a column chunk") != std::string::npos);

  const std::string short_count = with_footer(good, [](pq::FileMetaData& m) {
    m.num_rows = 32;
    m.row_groups[0].num_rows = 32;
    m.row_groups[0].columns[0].meta_data->num_values = 32;
  });
  const InputError past = read_error(short_count);
  CHECK(past.field() == "column 'x'");
  CHECK(past.problem() == "page of 8 values, but only 0 rows of the row group are left (a page past num_rows)");
}
