#pragma once
/// \file
/// A parquet writer for flat tables (the counterpart of reader.hpp), e.g. for submission files and tests.
///
/// Writes REQUIRED or OPTIONAL leaf columns of the Table (Column::repetition), split into row groups and data
/// pages of a fixed number of rows, with PLAIN or dictionary encoding, data pages v1 or v2, RLE definition
/// levels and any codec of codec.hpp. Dictionary columns follow the two conventions readers meet: with v1
/// pages PLAIN_DICTIONARY (dictionary page and data pages), with v2 pages a PLAIN dictionary page and
/// RLE_DICTIONARY data pages. Output is deterministic. Thread safety: no shared state.

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "dyngraph/forecast/parquet/codec.hpp"
#include "dyngraph/forecast/parquet/metadata.hpp"
#include "dyngraph/forecast/parquet/rle.hpp"
#include "dyngraph/forecast/parquet/table.hpp"
#include "dyngraph/forecast/parquet/thrift.hpp"
#include "dyngraph/util/atomic_file.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph::forecast::parquet {

enum class PageVersion { V1, V2 };

struct WriteOptions {
  Codec codec = Codec::Snappy;
  bool dictionary = false;  ///< dictionary-encode every column
  PageVersion page_version = PageVersion::V1;
  Index row_group_rows = Index{1} << 20;  ///< rows per row group (> 0)
  Index page_rows = Index{1} << 14;       ///< rows per data page (> 0)
  std::string created_by = "dyngraph";
  std::vector<KeyValue> key_value_metadata;
};

namespace detail {

/// Appends PLAIN encodings of values[rows[i]] to `out` (accumulates).
template <class T>
void encode_plain(const std::vector<T>& values, const std::vector<std::size_t>& rows, PhysicalType type, std::string& out) {
  auto put = [&](const void* p, std::size_t n) { out.append(static_cast<const char*>(p), n); };
  if constexpr (std::is_same_v<T, bool>) {
    std::uint8_t byte = 0;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (values[rows[i]]) byte = static_cast<std::uint8_t>(byte | (1u << (i % 8)));
      if (i % 8 == 7) {
        out.push_back(static_cast<char>(byte));
        byte = 0;
      }
    }
    if (rows.size() % 8 != 0) out.push_back(static_cast<char>(byte));
  } else if constexpr (std::is_same_v<T, std::int64_t>) {
    for (std::size_t r : rows) {
      if (type == PhysicalType::Int32) {
        const auto v = static_cast<std::int32_t>(values[r]);
        put(&v, 4);
      } else {
        put(&values[r], 8);
      }
    }
  } else if constexpr (std::is_same_v<T, double>) {
    for (std::size_t r : rows) {
      if (type == PhysicalType::Float) {
        const auto v = static_cast<float>(values[r]);
        put(&v, 4);
      } else {
        put(&values[r], 8);
      }
    }
  } else {
    for (std::size_t r : rows) {
      if (type == PhysicalType::ByteArray) {
        const auto len = static_cast<std::uint32_t>(values[r].size());
        put(&len, 4);
      }
      out.append(values[r]);
    }
  }
}

/// A key that orders values for the dictionary (doubles by bit pattern, so NaN and -0.0 stay distinct).
template <class T>
auto dictionary_key(const T& v) {
  if constexpr (std::is_same_v<T, double>) {
    std::uint64_t bits;
    std::memcpy(&bits, &v, 8);
    return bits;
  } else {
    return T(v);
  }
}

/// Appends one page (header + payload) to `out`; returns the uncompressed size including the header.
inline std::int64_t append_page(PageHeader header, std::string_view uncompressed_prefix, std::string_view body, Codec codec,
                                bool compress_prefix, std::string& out) {
  std::string payload;
  if (compress_prefix) {
    std::string all(uncompressed_prefix);
    all.append(body);
    payload = compress(codec, all);
  } else {
    payload = std::string(uncompressed_prefix) + compress(codec, body);
  }
  header.uncompressed_page_size = static_cast<std::int32_t>(uncompressed_prefix.size() + body.size());
  header.compressed_page_size = static_cast<std::int32_t>(payload.size());
  ThriftWriter w;
  write_page_header(w, header);
  out.append(w.bytes());
  out.append(payload);
  return static_cast<std::int64_t>(w.bytes().size()) + header.uncompressed_page_size;
}

/// Writes rows [begin, end) of a column as one column chunk at the end of `out`; returns its metadata.
template <class T>
ColumnChunk write_chunk(const Column& col, const std::vector<T>& values, std::size_t begin, std::size_t end,
                        const WriteOptions& opt, std::string& out) {
  ColumnMetaData m;
  m.type = col.type;
  m.path_in_schema = {col.name};
  m.codec = opt.codec;
  m.num_values = static_cast<std::int64_t>(end - begin);
  const std::int64_t chunk_start = static_cast<std::int64_t>(out.size());
  const bool optional = col.repetition == Repetition::Optional;
  const bool v2 = opt.page_version == PageVersion::V2;

  // Dictionary: distinct present values in order of first appearance.
  std::vector<std::uint32_t> index_of_row;
  if (opt.dictionary) {
    std::map<decltype(dictionary_key(values[0])), std::uint32_t> ids;
    std::vector<std::size_t> dict_rows;
    index_of_row.assign(end - begin, 0);
    for (std::size_t r = begin; r < end; ++r) {
      if (!col.valid[r]) continue;
      auto [it, inserted] = ids.emplace(dictionary_key(values[r]), static_cast<std::uint32_t>(dict_rows.size()));
      if (inserted) dict_rows.push_back(r);
      index_of_row[r - begin] = it->second;
    }
    std::string dict;
    encode_plain(values, dict_rows, col.type, dict);
    PageHeader h;
    h.type = PageType::DictionaryPage;
    h.dictionary_page = DictionaryPageHeader{static_cast<std::int32_t>(dict_rows.size()),
                                             v2 ? Encoding::Plain : Encoding::PlainDictionary, false};
    m.dictionary_page_offset = static_cast<std::int64_t>(out.size());
    m.total_uncompressed_size += append_page(h, {}, dict, opt.codec, true, out);
  }
  const Encoding value_encoding =
      !opt.dictionary ? Encoding::Plain : (v2 ? Encoding::RleDictionary : Encoding::PlainDictionary);
  m.encodings = {value_encoding, Encoding::Rle};
  m.data_page_offset = static_cast<std::int64_t>(out.size());

  const auto page_rows = static_cast<std::size_t>(opt.page_rows);
  std::vector<std::uint32_t> levels, indices;
  std::vector<std::size_t> present;
  for (std::size_t p = begin; p < end || (p == begin && begin == end); p += page_rows) {
    const std::size_t q = std::min(end, p + page_rows);
    levels.clear();
    present.clear();
    indices.clear();
    for (std::size_t r = p; r < q; ++r) {
      levels.push_back(col.valid[r]);
      if (!col.valid[r]) continue;
      present.push_back(r);
      if (opt.dictionary) indices.push_back(index_of_row[r - begin]);
    }
    std::string level_bytes, body;
    if (optional) encode_rle_hybrid(levels.data(), levels.size(), 1, level_bytes);
    if (opt.dictionary) {
      std::uint32_t max_index = 0;
      for (std::uint32_t i : indices) max_index = std::max(max_index, i);
      const int width = bit_width_for(max_index);
      body.push_back(static_cast<char>(width));
      encode_rle_hybrid(indices.data(), indices.size(), width, body);
    } else {
      encode_plain(values, present, col.type, body);
    }
    const auto num = static_cast<std::int32_t>(q - p);
    PageHeader h;
    if (v2) {
      h.type = PageType::DataPageV2;
      h.data_page_v2 = DataPageHeaderV2{num, static_cast<std::int32_t>(levels.size() - present.size()), num,
                                        value_encoding, static_cast<std::int32_t>(level_bytes.size()), 0,
                                        opt.codec != Codec::Uncompressed};
      m.total_uncompressed_size += append_page(h, level_bytes, body, opt.codec, false, out);
    } else {
      h.type = PageType::DataPage;
      h.data_page = DataPageHeader{num, value_encoding, Encoding::Rle, Encoding::Rle};
      std::string prefix;
      if (optional) {
        const auto len = static_cast<std::uint32_t>(level_bytes.size());
        prefix.append(reinterpret_cast<const char*>(&len), 4);
        prefix.append(level_bytes);
      }
      m.total_uncompressed_size += append_page(h, prefix, body, opt.codec, true, out);
    }
    if (begin == end) break;
  }
  m.total_compressed_size = static_cast<std::int64_t>(out.size()) - chunk_start;
  ColumnChunk c;
  c.file_offset = chunk_start;
  c.meta_data = m;
  return c;
}

}  // namespace detail

/// Encodes `table` as a parquet file (returns the bytes). Every column must have table.num_rows rows, a value
/// vector of the alternative value_kind(type), and FIXED_LEN_BYTE_ARRAY values of type_length bytes.
/// Throws Error on an inconsistent table, an INT96 column, an unsupported codec or non-positive row counts.
DYNGRAPH_DECL std::string write_parquet_bytes(const Table& table, const WriteOptions& opt = {})
#if DYNGRAPH_FUNCTION_BODIES
{
  if (opt.row_group_rows <= 0 || opt.page_rows <= 0) throw Error("write_parquet: row_group_rows and page_rows must be > 0");
  if (!is_supported(opt.codec)) throw Error("write_parquet: codec " + to_string(opt.codec) + " is not supported");
  const auto rows = static_cast<std::size_t>(table.num_rows);
  for (const Column& c : table.columns) {
    const std::size_t n = std::visit([](const auto& v) { return v.size(); }, c.values);
    if (c.valid.size() != rows || n != rows)
      throw Error("write_parquet: column '" + c.name + "' has " + std::to_string(n) + " values, the table " +
                  std::to_string(rows) + " rows");
    if (c.type == PhysicalType::Int96 || c.values.index() != value_kind(c.type))
      throw Error("write_parquet: column '" + c.name + "' cannot be written as " + to_string(c.type));
    if (c.repetition == Repetition::Repeated) throw Error("write_parquet: column '" + c.name + "' is REPEATED");
    if (c.type == PhysicalType::FixedLenByteArray) {
      for (const std::string& s : std::get<std::vector<std::string>>(c.values))
        if (c.type_length <= 0 || s.size() != static_cast<std::size_t>(c.type_length))
          throw Error("write_parquet: column '" + c.name + "' has a value that is not type_length bytes long");
    }
  }

  FileMetaData f;
  f.version = 1;
  f.num_rows = table.num_rows;
  f.created_by = opt.created_by;
  f.key_value_metadata = opt.key_value_metadata;
  SchemaElement root;
  root.name = "schema";
  root.num_children = static_cast<std::int32_t>(table.columns.size());
  f.schema.push_back(root);
  for (const Column& c : table.columns) {
    SchemaElement e;
    e.type = c.type;
    e.type_length = c.type_length;
    e.repetition = c.repetition;
    e.name = c.name;
    e.converted_type = c.converted_type;
    f.schema.push_back(e);
  }

  std::string out(detail::magic);
  const auto group_rows = static_cast<std::size_t>(opt.row_group_rows);
  for (std::size_t begin = 0; begin < rows || (begin == 0 && rows == 0); begin += group_rows) {
    const std::size_t end = std::min(rows, begin + group_rows);
    RowGroup g;
    g.num_rows = static_cast<std::int64_t>(end - begin);
    for (const Column& c : table.columns) {
      g.columns.push_back(std::visit(
          [&](const auto& values) { return detail::write_chunk(c, values, begin, end, opt, out); }, c.values));
      g.total_byte_size += g.columns.back().meta_data->total_uncompressed_size;
    }
    f.row_groups.push_back(std::move(g));
    if (rows == 0) break;
  }

  ThriftWriter w;
  write_file_metadata(w, f);
  const auto footer_len = static_cast<std::uint32_t>(w.bytes().size());
  out.append(w.bytes());
  out.append(reinterpret_cast<const char*>(&footer_len), 4);
  out.append(detail::magic);
  return out;
}
#else
;
#endif

/// Writes `table` to `path` atomically (write_file_atomically). Throws as write_parquet_bytes, or Error on I/O.
inline void write_parquet(const std::filesystem::path& path, const Table& table, const WriteOptions& opt = {}) {
  write_file_atomically(path, write_parquet_bytes(table, opt));
}

}  // namespace dyngraph::forecast::parquet
