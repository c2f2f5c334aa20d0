// Parquet reader on bad input: each defect gives an InputError (or UnsupportedError) naming the file, the
// byte offset and, where known, the column; random truncations and byte flips never crash.
#include <cstdint>
#include <random>
#include <string>

#include <doctest/doctest.h>

#include "parquet_support.hpp"

namespace pq = dyngraph::forecast::parquet;
using dyngraph::InputError;
using dyngraph::UnsupportedError;
using dyngraph::testing::with_footer;

namespace {

pq::Table small_table() {
  std::vector<double> x;
  std::vector<std::string> s;
  std::vector<std::uint8_t> valid;
  for (int i = 0; i < 40; ++i) {
    x.push_back(i * 0.5);
    s.push_back(i % 3 ? "car" : "bus");
    valid.push_back(i % 5 != 0);
  }
  pq::Table t;
  t.num_rows = 40;
  t.columns.push_back(pq::make_column("x", pq::PhysicalType::Double, x, valid));
  t.columns.push_back(pq::make_column("kind", pq::PhysicalType::ByteArray, s));
  return t;
}

std::string small_file(pq::Codec codec, bool dictionary) {
  pq::WriteOptions opt;
  opt.codec = codec;
  opt.dictionary = dictionary;
  return pq::write_parquet_bytes(small_table(), opt);
}

/// Runs read_parquet_bytes and returns the InputError it must throw.
template <class E = InputError>
E read_error(const std::string& bytes) {
  try {
    pq::read_parquet_bytes(bytes, "bad.parquet");
  } catch (const E& e) {
    return e;
  }
  FAIL("read_parquet_bytes did not throw");
  throw;
}

}  // namespace

TEST_CASE("file-level defects: size, magic, footer length, thrift") {
  const std::string good = small_file(pq::Codec::Snappy, false);
  SUBCASE("too short") {
    const auto e = read_error(good.substr(0, 7));
    CHECK(e.file() == "bad.parquet");
    CHECK(e.byte_offset() == 0u);
  }
  SUBCASE("wrong magic at the start") {
    std::string b = good;
    b[1] = 'X';
    const auto e = read_error(b);
    CHECK(e.field() == "magic");
    CHECK(e.byte_offset() == 0u);
  }
  SUBCASE("truncated: no magic at the end") {
    const auto e = read_error(good.substr(0, good.size() - 3));
    CHECK(e.field() == "magic");
    CHECK(e.byte_offset() == good.size() - 3 - 4);
  }
  SUBCASE("footer length beyond the file") {
    std::string b = good;
    const std::uint32_t len = static_cast<std::uint32_t>(good.size());
    std::memcpy(b.data() + b.size() - 8, &len, 4);
    const auto e = read_error(b);
    CHECK(e.field() == "footer length");
    CHECK(e.byte_offset() == good.size() - 8);
  }
  SUBCASE("corrupt thrift in the footer") {
    std::uint32_t len;
    std::memcpy(&len, good.data() + good.size() - 8, 4);
    std::string b = good;
    for (std::size_t i = b.size() - 8 - len; i < b.size() - 8; ++i) b[i] = static_cast<char>(0xff);
    const auto e = read_error(b);
    CHECK(e.byte_offset() >= good.size() - 8 - len);
    CHECK(e.byte_offset() <= good.size() - 8);
  }
  SUBCASE("row counts that disagree") {
    const auto e = read_error(with_footer(good, [](pq::FileMetaData& m) { m.num_rows = 41; }));
    CHECK(e.field() == "FileMetaData.num_rows");
  }
}

TEST_CASE("column-level defects name the column") {
  SUBCASE("column chunk outside the file") {
    const std::string b = with_footer(small_file(pq::Codec::Snappy, false), [](pq::FileMetaData& m) {
      m.row_groups[0].columns[1].meta_data->total_compressed_size = 1 << 20;
    });
    const auto e = read_error(b);
    CHECK(e.field() == "column 'kind'");
  }
  SUBCASE("page larger than its column chunk") {
    const std::string good = small_file(pq::Codec::Uncompressed, false);
    const std::size_t header_len = dyngraph::testing::page_header_at(good, 4).second;
    const std::string b = with_footer(good, [&](pq::FileMetaData& m) {
      m.row_groups[0].columns[0].meta_data->total_compressed_size = static_cast<std::int64_t>(header_len + 10);
    });
    const auto e = read_error(b);
    CHECK(e.field() == "column 'x'");
    CHECK(e.byte_offset() == 4 + header_len);
    CHECK(e.problem().find("runs past the end of the column chunk") != std::string::npos);
  }
  SUBCASE("dictionary page claiming fewer values than its bytes hold") {
    const std::string good = small_file(pq::Codec::Uncompressed, true);
    auto [h, len] = dyngraph::testing::page_header_at(good, 4);
    REQUIRE(h.type == pq::PageType::DictionaryPage);
    REQUIRE(h.dictionary_page->num_values == 32);  // x has 32 distinct present values
    h.dictionary_page->num_values = 3;
    const auto e = read_error(dyngraph::testing::with_page_header(good, 4, h));
    CHECK(e.field() == "column 'x'");
    CHECK(e.problem().find("dictionary page: ") != std::string::npos);
    CHECK(e.problem().find("bytes left unused") != std::string::npos);
  }
  SUBCASE("decompression failures, one per codec") {
    for (pq::Codec codec : {pq::Codec::Snappy, pq::Codec::Gzip, pq::Codec::Zstd}) {
      CAPTURE(pq::to_string(codec));
      std::string b = small_file(codec, false);
      const auto [h, len] = dyngraph::testing::page_header_at(b, 4);
      for (std::size_t i = 4 + len; i < 4 + len + static_cast<std::size_t>(h.compressed_page_size); ++i)
        b[i] = static_cast<char>(b[i] ^ 0x5a);
      const auto e = read_error(b);
      CHECK(e.field() == "column 'x'");
      CHECK(e.byte_offset() == 4 + len);
      CHECK(e.problem().find(pq::to_string(codec)) != std::string::npos);
    }
  }
  SUBCASE("uncompressed size in the page header differs from the data") {
    std::string good = small_file(pq::Codec::Zstd, false);
    auto [h, len] = dyngraph::testing::page_header_at(good, 4);
    h.uncompressed_page_size += 1;
    const auto e = read_error(dyngraph::testing::with_page_header(good, 4, h));
    CHECK(e.field() == "column 'x'");
  }
}

TEST_CASE("unsupported features throw UnsupportedError naming the column and the feature") {
  const std::string good = small_file(pq::Codec::Snappy, false);
  SUBCASE("codec") {
    const auto e = read_error<UnsupportedError>(
        with_footer(good, [](pq::FileMetaData& m) { m.row_groups[0].columns[1].meta_data->codec = pq::Codec::Lz4; }));
    CHECK(e.field() == "column 'kind'");
    CHECK(e.problem().find("LZ4") != std::string::npos);
  }
  SUBCASE("value encoding") {
    auto [h, len] = dyngraph::testing::page_header_at(good, 4);
    h.data_page->encoding = pq::Encoding::DeltaBinaryPacked;
    const auto e = read_error<UnsupportedError>(dyngraph::testing::with_page_header(good, 4, h));
    CHECK(e.field() == "column 'x'");
    CHECK(e.problem().find("DELTA_BINARY_PACKED") != std::string::npos);
  }
  SUBCASE("nested and repeated columns") {
    const auto e = read_error<UnsupportedError>(
        with_footer(good, [](pq::FileMetaData& m) { m.schema[2].repetition = pq::Repetition::Repeated; }));
    CHECK(e.field() == "column 'kind'");
    CHECK(e.problem().find("nested or repeated") != std::string::npos);
  }
  SUBCASE("INT96") {
    const auto e = read_error<UnsupportedError>(with_footer(good, [](pq::FileMetaData& m) {
      m.schema[1].type = pq::PhysicalType::Int96;
      m.row_groups[0].columns[0].meta_data->type = pq::PhysicalType::Int96;
    }));
    CHECK(e.field() == "column 'x'");
  }
}

TEST_CASE("an unknown footer field (long-form id) is skipped") {
  const std::string good = small_file(pq::Codec::Snappy, true);
  std::uint32_t len;
  std::memcpy(&len, good.data() + good.size() - 8, 4);
  // The footer's last byte is FileMetaData's stop byte; insert field 200, a struct with a string, before it.
  const std::string extra = std::string{0x0c, static_cast<char>(0x90), 0x03, 0x18, 0x02, 'h', 'i', 0x00};
  std::string b = good.substr(0, good.size() - 9) + extra + good.substr(good.size() - 9, 1);
  const std::uint32_t new_len = len + static_cast<std::uint32_t>(extra.size());
  b.append(reinterpret_cast<const char*>(&new_len), 4);
  b += "PAR1";
  const pq::Table got = pq::read_parquet_bytes(b, "mem");
  const pq::Table want = small_table();
  dyngraph::testing::check_same_column(got.columns[0], want.columns[0]);
  dyngraph::testing::check_same_column(got.columns[1], want.columns[1]);
}

namespace {

/// Reads `bytes`: it must parse to consistent columns or throw InputError. Counts the outcomes.
void parse_or_reject(const std::string& bytes, int& parsed, int& rejected) {
  try {
    const pq::Table t = pq::read_parquet_bytes(bytes, "fuzz.parquet");
    for (const pq::Column& c : t.columns) REQUIRE(c.size() == t.num_rows);
    ++parsed;
  } catch (const InputError& e) {
    CHECK(e.file() == "fuzz.parquet");
    ++rejected;
  }
}

}  // namespace

TEST_CASE("byte flips of dictionary-encoded v2 files with every codec parse or throw InputError") {
  std::mt19937 rng(77);
  for (pq::Codec codec : {pq::Codec::Uncompressed, pq::Codec::Snappy, pq::Codec::Gzip, pq::Codec::Zstd}) {
    CAPTURE(pq::to_string(codec));
    pq::WriteOptions opt;
    opt.codec = codec;
    opt.dictionary = true;
    opt.page_version = pq::PageVersion::V2;
    opt.page_rows = 13;
    const std::string good = pq::write_parquet_bytes(small_table(), opt);
    int parsed = 0, rejected = 0;
    for (int i = 0; i < 400; ++i) {
      std::string b = good;
      const std::size_t at = rng() % b.size();
      b[at] = static_cast<char>(b[at] ^ (1 + rng() % 255));
      parse_or_reject(b, parsed, rejected);
    }
    for (int i = 0; i < 50; ++i) parse_or_reject(good.substr(0, rng() % good.size()), parsed, rejected);
    CHECK(rejected > 50);
  }
}

TEST_CASE("random truncations and byte flips of the real file parse or throw InputError, nothing else") {
  const std::string good = dyngraph::testing::read_bytes(dyngraph::testing::av2_scenario_parquet());
  std::mt19937 rng(20261214);
  int parsed = 0, rejected = 0;
  auto attempt = [&](const std::string& bytes) { parse_or_reject(bytes, parsed, rejected); };
  for (int i = 0; i < 200; ++i) attempt(good.substr(0, rng() % good.size()));
  for (int i = 0; i < 1500; ++i) {
    std::string b = good;
    // Half the flips hit the footer and the page headers' neighbourhood at the end, where structure lives.
    const std::size_t at = i % 2 ? rng() % b.size() : b.size() - 1 - rng() % 2500;
    b[at] = static_cast<char>(b[at] ^ (1 + rng() % 255));
    attempt(b);
  }
  MESSAGE("parsed " << parsed << ", rejected " << rejected);
  CHECK(rejected > 200);
  CHECK(parsed > 0);
}
