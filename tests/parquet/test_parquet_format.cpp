// Parquet reader: thrift compact decoding, the RLE/bit-packed hybrid, the real fastparquet file, and round
// trips through the writer for every codec, page version and encoding.
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "parquet_support.hpp"

namespace pq = dyngraph::forecast::parquet;
using dyngraph::testing::check_same_column;

namespace {

std::string bytes_of(std::initializer_list<int> v) {
  std::string s;
  for (int b : v) s.push_back(static_cast<char>(b));
  return s;
}

pq::ThriftReader reader_of(const std::string& s) {
  return pq::ThriftReader(reinterpret_cast<const std::uint8_t*>(s.data()), s.size(), "mem", 100);
}

}  // namespace

TEST_CASE("thrift compact: known fields are read and every kind of unknown field is skipped") {
  // Hand-encoded struct (compact protocol spec): known i32 fields 1 and 303 around unknown fields of every type.
  // Short headers carry the id delta (here 1) in the high nibble.
  std::string s = bytes_of({0x15, 0x0a,               // 1: i32 5
                            0x11,                     // 2: bool true
                            0x17});                   // 3: double ...
  const double d = 2.5;
  s.append(reinterpret_cast<const char*>(&d), 8);
  s += bytes_of({0x18, 0x02, 'a', 'b',                // 4: binary "ab"
                 0x19, 0x26, 0x02, 0x04,              // 5: list<i64> [1, 2]
                 0x1b, 0x01, 0x85, 0x01, 'k', 0x02,   // 6: map<binary, i32> {"k": 1}
                 0x1c, 0x19, 0x21, 0x01, 0x02, 0x00,  // 7: struct { 1: list<bool> [true, false] }
                 0x04, 0xd8, 0x04, 0x01,              // 300 (long form): i16 -1
                 0x1a, 0xf5, 0x10});                  // 301: set<i32> of 16 (long size form)
  s += std::string(16, '\0');
  s += bytes_of({0x13, 0x7f,                          // 302: byte
                 0x15, 0x05,                          // 303: i32 -3
                 0x00});
  auto r = reader_of(s);
  std::vector<std::int16_t> ids;
  std::int32_t first = 0, last = 0;
  pq::detail::read_struct(r, [&](std::int16_t id, pq::ThriftType t) {
    ids.push_back(id);
    if (id == 1) first = r.read_i32("f1");
    else if (id == 303) last = r.read_i32("f303");
    else r.skip(t);
  });
  CHECK(first == 5);
  CHECK(last == -3);
  CHECK(ids == std::vector<std::int16_t>{1, 2, 3, 4, 5, 6, 7, 300, 301, 302, 303});
  CHECK(r.position() == s.size());
}

TEST_CASE("thrift compact: malformed input throws InputError with the absolute offset") {
  SUBCASE("truncated varint") {
    const std::string s = bytes_of({0x15, 0x80});
    auto r = reader_of(s);
    try {
      pq::detail::read_struct(r, [&](std::int16_t, pq::ThriftType) { r.read_i32("x"); });
      FAIL("no throw");
    } catch (const dyngraph::InputError& e) {
      CHECK(e.byte_offset() == 102u);
      CHECK(e.file() == "mem");
    }
  }
  SUBCASE("binary longer than the data") {
    const std::string s = bytes_of({0x18, 0x7f, 'a'});
    auto r = reader_of(s);
    CHECK_THROWS_AS(pq::detail::read_struct(r, [&](std::int16_t, pq::ThriftType t) { r.skip(t); }), dyngraph::InputError);
  }
  SUBCASE("list size beyond the data") {
    const std::string s = bytes_of({0x19, 0xf5, 0xff, 0xff, 0x03});
    auto r = reader_of(s);
    CHECK_THROWS_AS(pq::detail::read_struct(r, [&](std::int16_t, pq::ThriftType t) { r.skip(t); }), dyngraph::InputError);
  }
  SUBCASE("nesting deeper than the limit") {
    std::string s;
    for (int i = 0; i < 40; ++i) s.push_back(0x1c);  // field 1: struct, again and again
    auto r = reader_of(s);
    CHECK_THROWS_AS(pq::detail::read_struct(r, [&](std::int16_t, pq::ThriftType t) { r.skip(t); }), dyngraph::InputError);
  }
  SUBCASE("unknown type nibble") {
    const std::string s = bytes_of({0x1e});
    auto r = reader_of(s);
    CHECK_THROWS_AS(pq::detail::read_struct(r, [&](std::int16_t, pq::ThriftType t) { r.skip(t); }), dyngraph::InputError);
  }
  SUBCASE("required field missing") {
    const std::string s = bytes_of({0x15, 0x02, 0x00});  // PageHeader with only `type`
    auto r = reader_of(s);
    CHECK_THROWS_WITH_AS(pq::read_page_header(r), doctest::Contains("uncompressed_page_size"), dyngraph::InputError);
  }
}

TEST_CASE("RLE/bit-packed hybrid: the spec's examples, and encoder/decoder agreement") {
  const pq::PageContext ctx{"mem", 0, "c"};
  SUBCASE("bit-packed 0..7 at width 3 is 0x88 0xc6 0xfa") {
    const std::string s = bytes_of({0x03, 0x88, 0xc6, 0xfa});
    std::vector<std::uint32_t> out(8);
    CHECK(pq::decode_rle_hybrid(s, 3, 8, out.data(), ctx, "t") == 4);
    CHECK(out == std::vector<std::uint32_t>{0, 1, 2, 3, 4, 5, 6, 7});
    std::string enc;
    pq::encode_rle_hybrid(out.data(), out.size(), 3, enc);
    CHECK(enc == s);
  }
  SUBCASE("RLE run of ten 5s, then a bit-packed group") {
    const std::string s = bytes_of({0x14, 0x05, 0x03, 0x88, 0xc6, 0xfa});
    std::vector<std::uint32_t> out(13);
    pq::decode_rle_hybrid(s, 3, 13, out.data(), ctx, "t");
    CHECK(out == std::vector<std::uint32_t>{5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 0, 1, 2});
  }
  SUBCASE("wide values (width 20) and runs round trip") {
    std::mt19937 rng(7);
    std::vector<std::uint32_t> v;
    for (int i = 0; i < 300; ++i) v.push_back(i % 50 < 20 ? 777u : rng() % (1u << 20));
    std::string enc;
    pq::encode_rle_hybrid(v.data(), v.size(), 20, enc);
    std::vector<std::uint32_t> out(v.size());
    pq::decode_rle_hybrid(enc, 20, v.size(), out.data(), ctx, "t");
    CHECK(out == v);
  }
  SUBCASE("data too short and bad widths throw") {
    std::vector<std::uint32_t> out(16);
    CHECK_THROWS_AS(pq::decode_rle_hybrid(bytes_of({0x03, 0x88}), 3, 8, out.data(), ctx, "t"), dyngraph::InputError);
    CHECK_THROWS_AS(pq::decode_rle_hybrid(bytes_of({0x14, 0x05}), 3, 11, out.data(), ctx, "t"), dyngraph::InputError);
    CHECK_THROWS_AS(pq::decode_rle_hybrid(bytes_of({0x14, 0x09}), 3, 5, out.data(), ctx, "t"), dyngraph::InputError);
    CHECK_THROWS_AS(pq::decode_rle_hybrid(bytes_of({0x14, 0x05}), 33, 5, out.data(), ctx, "t"), dyngraph::InputError);
  }
}

TEST_CASE("the real AV2 scenario file (fastparquet, PLAIN, SNAPPY, all columns OPTIONAL)") {
  const auto path = dyngraph::testing::av2_scenario_parquet();
  const pq::Table t = pq::read_parquet(path);
  CHECK(t.source == path.string());
  CHECK(t.num_rows == 2434);
  REQUIRE(t.columns.size() == 18);
  CHECK(t.columns[0].name == "observed");
  CHECK(t.columns[0].type == pq::PhysicalType::Boolean);
  CHECK(t.columns[16].name == "map_id");
  CHECK(t.columns[16].converted_type == pq::converted::uint_64);
  for (const pq::Column& c : t.columns) {
    CHECK(c.size() == 2434);
    CHECK(c.repetition == pq::Repetition::Optional);
    CHECK(c.null_count() == 0);
  }
  // Values visible in the file's first rows: track 138902, a vehicle, fragment, timesteps 0, 1, 2.
  CHECK(t.strings("track_id")[0] == "138902");
  CHECK(t.strings("object_type")[0] == "vehicle");
  CHECK(t.int64s("object_category")[0] == 0);
  CHECK(t.int64s("timestep")[2] == 2);
  CHECK(t.strings("city")[100] == "austin");
  CHECK(t.strings("scenario_id")[2433] == "0a1e6f0a-1817-4a98-b02e-db8c9327d151");
  CHECK(t.int64s("num_timestamps")[5] == 110);
  // observed is true exactly for timesteps 0..49 (domain notes).
  const auto& observed = t.bools("observed");
  const auto& step = t.int64s("timestep");
  int mismatches = 0;
  for (std::size_t i = 0; i < observed.size(); ++i) mismatches += observed[i] != (step[i] <= 49);
  CHECK(mismatches == 0);

  SUBCASE("a column subset keeps schema order; unknown names and wrong types throw") {
    pq::ReadOptions opt;
    opt.columns = {"heading", "track_id"};
    const pq::Table s = pq::read_parquet(path, opt);
    REQUIRE(s.columns.size() == 2);
    CHECK(s.columns[0].name == "track_id");
    CHECK(s.columns[1].name == "heading");
    opt.columns = {"no_such_column"};
    CHECK_THROWS_WITH_AS(pq::read_parquet(path, opt), doctest::Contains("no_such_column"), dyngraph::InputError);
    CHECK_THROWS_WITH_AS(t.doubles("track_id"), doctest::Contains("BYTE_ARRAY"), dyngraph::InputError);
    CHECK_THROWS_WITH_AS(t.column("nope"), doctest::Contains("missing"), dyngraph::InputError);
  }
}

namespace {

/// A table with a column of every supported physical type, nulls in the OPTIONAL ones, and repeats (so
/// dictionaries are smaller than the columns).
pq::Table sample_table(std::size_t rows, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<bool> b;
  std::vector<std::int64_t> i32, i64;
  std::vector<double> f32, f64;
  std::vector<std::string> str, fixed;
  std::vector<std::uint8_t> v_b, v_i64, v_f64, v_str;
  for (std::size_t r = 0; r < rows; ++r) {
    const bool null_b = rng() % 5 == 0, null_i = rng() % 3 == 0, null_d = r % 11 < 4, null_s = rng() % 4 == 0;
    b.push_back(!null_b && rng() % 2 == 0);
    v_b.push_back(!null_b);
    i32.push_back(static_cast<std::int32_t>(rng()) / (r % 3 == 0 ? 1 : 65536));
    i64.push_back(null_i ? 0 : static_cast<std::int64_t>((std::uint64_t{rng()} << 32) | rng()) / (r % 2 ? 1 : 1000000007));
    v_i64.push_back(!null_i);
    f32.push_back(static_cast<double>(static_cast<float>(static_cast<int>(rng() % 2001) - 1000) / 8.0f));
    f64.push_back(null_d ? std::numeric_limits<double>::quiet_NaN()
                         : (r % 7 == 0 ? -0.0 : std::ldexp(static_cast<double>(rng()), -20) - 1000.0));
    v_f64.push_back(!null_d);
    str.push_back(null_s ? "" : (r % 3 == 0 ? std::string("vehicle") : "id" + std::to_string(rng() % 40)));
    v_str.push_back(!null_s);
    fixed.push_back(std::string{static_cast<char>('a' + r % 26), static_cast<char>(r % 256), '\0'});
  }
  pq::Table t;
  t.num_rows = static_cast<dyngraph::Index>(rows);
  t.columns.push_back(pq::make_column("flag", pq::PhysicalType::Boolean, b, v_b));
  t.columns.push_back(pq::make_column("small", pq::PhysicalType::Int32, i32));
  t.columns.push_back(pq::make_column("big", pq::PhysicalType::Int64, i64, v_i64));
  t.columns.push_back(pq::make_column("single", pq::PhysicalType::Float, f32));
  t.columns.push_back(pq::make_column("x", pq::PhysicalType::Double, f64, v_f64));
  t.columns.push_back(pq::make_column("name", pq::PhysicalType::ByteArray, str, v_str));
  pq::Column fl = pq::make_column("fixed", pq::PhysicalType::FixedLenByteArray, fixed);
  fl.type_length = 3;
  t.columns.push_back(fl);
  return t;
}

}  // namespace

TEST_CASE("writer -> reader round trip: every codec, page version and encoding, several row groups and pages") {
  const pq::Table want = sample_table(101, 3);
  for (pq::Codec codec : {pq::Codec::Uncompressed, pq::Codec::Snappy, pq::Codec::Gzip, pq::Codec::Zstd}) {
    for (pq::PageVersion version : {pq::PageVersion::V1, pq::PageVersion::V2}) {
      for (bool dictionary : {false, true}) {
        CAPTURE(pq::to_string(codec));
        CAPTURE(version == pq::PageVersion::V2);
        CAPTURE(dictionary);
        pq::WriteOptions opt;
        opt.codec = codec;
        opt.page_version = version;
        opt.dictionary = dictionary;
        opt.row_group_rows = 40;
        opt.page_rows = 16;
        const std::string bytes = pq::write_parquet_bytes(want, opt);
        const pq::FileMetaData meta = pq::read_parquet_metadata(bytes, "mem");
        CHECK(meta.row_groups.size() == 3);
        const pq::ColumnMetaData& m = *meta.row_groups[0].columns[4].meta_data;
        CHECK(m.codec == codec);
        CHECK(m.dictionary_page_offset.has_value() == dictionary);
        // The second page of a column chunk starts where the first ends: check its header type.
        const auto [first, first_len] = dyngraph::testing::page_header_at(bytes, static_cast<std::size_t>(m.data_page_offset));
        CHECK(first.type == (version == pq::PageVersion::V2 ? pq::PageType::DataPageV2 : pq::PageType::DataPage));
        const pq::Table got = pq::read_parquet_bytes(bytes, "mem");
        CHECK(got.num_rows == want.num_rows);
        REQUIRE(got.columns.size() == want.columns.size());
        for (std::size_t c = 0; c < want.columns.size(); ++c) check_same_column(got.columns[c], want.columns[c]);
        // Null doubles read back as NaN.
        CHECK(std::isnan(got.doubles("x")[0]));
      }
    }
  }
}

TEST_CASE("writer: empty tables, all-null columns, and files on disk") {
  SUBCASE("zero rows") {
    pq::Table t = sample_table(0, 1);
    const pq::Table got = pq::read_parquet_bytes(pq::write_parquet_bytes(t), "mem");
    CHECK(got.num_rows == 0);
    CHECK(got.columns.size() == 7);
  }
  SUBCASE("an all-null OPTIONAL column, dictionary-encoded") {
    pq::Table t;
    t.num_rows = 50;
    t.columns.push_back(pq::make_column("n", pq::PhysicalType::Double, std::vector<double>(50, 0.0),
                                        std::vector<std::uint8_t>(50, 0)));
    pq::WriteOptions opt;
    opt.dictionary = true;
    const pq::Table got = pq::read_parquet_bytes(pq::write_parquet_bytes(t, opt), "mem");
    CHECK(got.columns[0].null_count() == 50);
  }
  SUBCASE("write_parquet writes atomically to a file read_parquet reads") {
    dyngraph::testing::ScratchDir dir("parquet");
    const pq::Table want = sample_table(30, 9);
    pq::write_parquet(dir.path() / "t.parquet", want);
    const pq::Table got = pq::read_parquet(dir.path() / "t.parquet");
    for (std::size_t c = 0; c < want.columns.size(); ++c) check_same_column(got.columns[c], want.columns[c]);
  }
  SUBCASE("inconsistent tables are refused") {
    pq::Table t = sample_table(5, 1);
    t.num_rows = 6;
    CHECK_THROWS_AS(pq::write_parquet_bytes(t), dyngraph::Error);
    CHECK_THROWS_AS(pq::make_column("bad", pq::PhysicalType::Double, std::vector<std::int64_t>{1}), dyngraph::Error);
  }
}

TEST_CASE("writer conventions other than ours: RLE booleans, a dictionary page reached via data_page_offset") {
  SUBCASE("a BOOLEAN page with RLE values (4-byte length + hybrid at width 1)") {
    std::vector<bool> flags;
    for (int i = 0; i < 20; ++i) flags.push_back(i % 3 == 0 || i >= 12);  // bit-packed group, then a run
    pq::Table t;
    t.num_rows = 20;
    t.columns.push_back(pq::make_column("flag", pq::PhysicalType::Boolean, flags));
    pq::WriteOptions opt;
    opt.codec = pq::Codec::Uncompressed;
    const std::string plain = pq::write_parquet_bytes(t, opt);
    // Replace the PLAIN page by an RLE one and point the footer at it.
    auto [h, len] = dyngraph::testing::page_header_at(plain, 4);
    const std::vector<std::uint32_t> bits(flags.begin(), flags.end());
    std::string rle;
    pq::encode_rle_hybrid(bits.data(), bits.size(), 1, rle);
    const auto rle_len = static_cast<std::uint32_t>(rle.size());
    std::string body(reinterpret_cast<const char*>(&rle_len), 4);
    body += rle;
    h.data_page->encoding = pq::Encoding::Rle;
    h.uncompressed_page_size = h.compressed_page_size = static_cast<std::int32_t>(body.size());
    pq::ThriftWriter w;
    pq::write_page_header(w, h);
    const std::size_t old_chunk = len + 3;  // header + ceil(20 / 8) PLAIN bytes
    const std::string rebuilt = "PAR1" + w.bytes() + body + plain.substr(4 + old_chunk);
    const auto chunk = static_cast<std::int64_t>(w.bytes().size() + body.size());
    const std::string file = dyngraph::testing::with_footer(rebuilt, [&](pq::FileMetaData& m) {
      m.row_groups[0].columns[0].meta_data->total_compressed_size = chunk;
      m.row_groups[0].columns[0].meta_data->total_uncompressed_size = chunk;
    });
    const pq::Table got = pq::read_parquet_bytes(file, "mem");
    CHECK(got.bools("flag") == flags);
  }
  SUBCASE("dictionary_page_offset unset, data_page_offset at the dictionary page") {
    const pq::Table want = sample_table(60, 4);
    pq::WriteOptions opt;
    opt.dictionary = true;
    const std::string file = dyngraph::testing::with_footer(pq::write_parquet_bytes(want, opt), [](pq::FileMetaData& m) {
      for (auto& g : m.row_groups)
        for (auto& c : g.columns) {
          c.meta_data->data_page_offset = *c.meta_data->dictionary_page_offset;
          c.meta_data->dictionary_page_offset.reset();
        }
    });
    const pq::Table got = pq::read_parquet_bytes(file, "mem");
    for (std::size_t c = 0; c < want.columns.size(); ++c) check_same_column(got.columns[c], want.columns[c]);
  }
}
