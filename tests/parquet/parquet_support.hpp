#pragma once
// Helpers for the parquet tests: reading files, rewriting a file's footer, and comparing tables.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <doctest/doctest.h>

#include "dyngraph/forecast/parquet.hpp"
#include "test_support.hpp"

namespace dyngraph::testing {

namespace pq = dyngraph::forecast::parquet;

inline std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  REQUIRE(in.good());
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

inline std::filesystem::path av2_scenario_parquet() {
  return data_dir() / "av2/forecasting_scenarios/0a1e6f0a-1817-4a98-b02e-db8c9327d151" /
         "scenario_0a1e6f0a-1817-4a98-b02e-db8c9327d151.parquet";
}

/// The file with its footer decoded, changed by `edit` and encoded again (data pages untouched).
template <class Edit>
std::string with_footer(const std::string& file, Edit&& edit) {
  pq::FileMetaData meta = pq::read_parquet_metadata(file, "edit");
  edit(meta);
  std::uint32_t old_len;
  std::memcpy(&old_len, file.data() + file.size() - 8, 4);
  std::string out = file.substr(0, file.size() - 8 - old_len);
  pq::ThriftWriter w;
  pq::write_file_metadata(w, meta);
  const auto len = static_cast<std::uint32_t>(w.bytes().size());
  out += w.bytes();
  out.append(reinterpret_cast<const char*>(&len), 4);
  out += "PAR1";
  return out;
}

/// Position and length of the page header at `offset` of `file`.
inline std::pair<pq::PageHeader, std::size_t> page_header_at(const std::string& file, std::size_t offset) {
  pq::ThriftReader r(reinterpret_cast<const std::uint8_t*>(file.data()) + offset, file.size() - offset, "page", offset);
  pq::PageHeader h = pq::read_page_header(r);
  return {h, r.position()};
}

/// Replaces the page header at `offset` by `h` encoded; the encoding must keep its length.
inline std::string with_page_header(const std::string& file, std::size_t offset, const pq::PageHeader& h) {
  const std::size_t old_len = page_header_at(file, offset).second;
  pq::ThriftWriter w;
  pq::write_page_header(w, h);
  REQUIRE(w.bytes().size() == old_len);
  std::string out = file;
  out.replace(offset, old_len, w.bytes());
  return out;
}

/// Checks two columns hold the same rows: names, types, validity, and values of the present rows (doubles
/// bit for bit).
inline void check_same_column(const pq::Column& got, const pq::Column& want) {
  CHECK(got.name == want.name);
  CHECK(got.type == want.type);
  CHECK(got.repetition == want.repetition);
  REQUIRE(got.valid == want.valid);
  REQUIRE(got.values.index() == want.values.index());
  std::visit(
      [&](const auto& w) {
        using V = std::decay_t<decltype(w)>;
        const V& g = std::get<V>(got.values);
        REQUIRE(g.size() == w.size());
        for (std::size_t i = 0; i < w.size(); ++i) {
          if (!want.valid[i]) continue;
          if constexpr (std::is_same_v<V, std::vector<double>>) {
            CHECK(std::memcmp(&g[i], &w[i], sizeof(double)) == 0);
          } else {
            CHECK(g[i] == w[i]);
          }
        }
      },
      want.values);
}

}  // namespace dyngraph::testing
