#pragma once
/// \file
/// Parquet file and page metadata (the subset of parquet.thrift a flat-table reader needs) and its thrift
/// compact decoding and encoding. Field ids follow parquet.thrift; fields not listed here are skipped on read
/// (statistics, column orders, indexes, encryption, logical types, ...). Missing required fields and fields of
/// the wrong thrift type throw InputError naming the struct field and the byte offset.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dyngraph/forecast/parquet/thrift.hpp"
#include "dyngraph/util/compiled_functions.hpp"

namespace dyngraph::forecast::parquet {

/// parquet.thrift Type.
enum class PhysicalType : std::int32_t {
  Boolean = 0,
  Int32 = 1,
  Int64 = 2,
  Int96 = 3,
  Float = 4,
  Double = 5,
  ByteArray = 6,
  FixedLenByteArray = 7,
};
/// parquet.thrift FieldRepetitionType.
enum class Repetition : std::int32_t { Required = 0, Optional = 1, Repeated = 2 };
/// parquet.thrift CompressionCodec.
enum class Codec : std::int32_t { Uncompressed = 0, Snappy = 1, Gzip = 2, Lzo = 3, Brotli = 4, Lz4 = 5, Zstd = 6, Lz4Raw = 7 };
/// parquet.thrift Encoding (values outside the list are kept as they are and reported as unsupported).
enum class Encoding : std::int32_t {
  Plain = 0,
  PlainDictionary = 2,
  Rle = 3,
  BitPacked = 4,
  DeltaBinaryPacked = 5,
  DeltaLengthByteArray = 6,
  DeltaByteArray = 7,
  RleDictionary = 8,
  ByteStreamSplit = 9,
};
/// parquet.thrift PageType.
enum class PageType : std::int32_t { DataPage = 0, IndexPage = 1, DictionaryPage = 2, DataPageV2 = 3 };

/// parquet.thrift ConvertedType values this library writes or interprets.
namespace converted {
inline constexpr std::int32_t utf8 = 0;
inline constexpr std::int32_t uint_64 = 14;
}  // namespace converted

DYNGRAPH_DECL std::string to_string(PhysicalType t)
#if DYNGRAPH_FUNCTION_BODIES
{
  switch (t) {
    case PhysicalType::Boolean: return "BOOLEAN";
    case PhysicalType::Int32: return "INT32";
    case PhysicalType::Int64: return "INT64";
    case PhysicalType::Int96: return "INT96";
    case PhysicalType::Float: return "FLOAT";
    case PhysicalType::Double: return "DOUBLE";
    case PhysicalType::ByteArray: return "BYTE_ARRAY";
    case PhysicalType::FixedLenByteArray: return "FIXED_LEN_BYTE_ARRAY";
  }
  return "type " + std::to_string(static_cast<std::int32_t>(t));
}
#else
;
#endif
DYNGRAPH_DECL std::string to_string(Codec c)
#if DYNGRAPH_FUNCTION_BODIES
{
  switch (c) {
    case Codec::Uncompressed: return "UNCOMPRESSED";
    case Codec::Snappy: return "SNAPPY";
    case Codec::Gzip: return "GZIP";
    case Codec::Lzo: return "LZO";
    case Codec::Brotli: return "BROTLI";
    case Codec::Lz4: return "LZ4";
    case Codec::Zstd: return "ZSTD";
    case Codec::Lz4Raw: return "LZ4_RAW";
  }
  return "codec " + std::to_string(static_cast<std::int32_t>(c));
}
#else
;
#endif
DYNGRAPH_DECL std::string to_string(Encoding e)
#if DYNGRAPH_FUNCTION_BODIES
{
  switch (e) {
    case Encoding::Plain: return "PLAIN";
    case Encoding::PlainDictionary: return "PLAIN_DICTIONARY";
    case Encoding::Rle: return "RLE";
    case Encoding::BitPacked: return "BIT_PACKED";
    case Encoding::DeltaBinaryPacked: return "DELTA_BINARY_PACKED";
    case Encoding::DeltaLengthByteArray: return "DELTA_LENGTH_BYTE_ARRAY";
    case Encoding::DeltaByteArray: return "DELTA_BYTE_ARRAY";
    case Encoding::RleDictionary: return "RLE_DICTIONARY";
    case Encoding::ByteStreamSplit: return "BYTE_STREAM_SPLIT";
  }
  return "encoding " + std::to_string(static_cast<std::int32_t>(e));
}
#else
;
#endif

struct SchemaElement {
  std::optional<PhysicalType> type;  ///< absent for groups (the root)
  std::int32_t type_length = 0;      ///< FIXED_LEN_BYTE_ARRAY width in bytes
  std::optional<Repetition> repetition;
  std::string name;
  std::int32_t num_children = 0;
  std::optional<std::int32_t> converted_type;
};

struct ColumnMetaData {
  PhysicalType type = PhysicalType::Int32;
  std::vector<Encoding> encodings;
  std::vector<std::string> path_in_schema;
  Codec codec = Codec::Uncompressed;
  std::int64_t num_values = 0;
  std::int64_t total_uncompressed_size = 0;
  std::int64_t total_compressed_size = 0;
  std::int64_t data_page_offset = 0;
  std::optional<std::int64_t> dictionary_page_offset;
};

struct ColumnChunk {
  std::string file_path;  ///< non-empty: the chunk lives in another file (not supported by the reader)
  std::int64_t file_offset = 0;
  std::optional<ColumnMetaData> meta_data;
};

struct RowGroup {
  std::vector<ColumnChunk> columns;
  std::int64_t total_byte_size = 0;
  std::int64_t num_rows = 0;
};

struct KeyValue {
  std::string key;
  std::optional<std::string> value;
};

struct FileMetaData {
  std::int32_t version = 1;
  std::vector<SchemaElement> schema;  ///< depth-first; schema[0] is the root group
  std::int64_t num_rows = 0;
  std::vector<RowGroup> row_groups;
  std::vector<KeyValue> key_value_metadata;
  std::string created_by;
};

struct DataPageHeader {
  std::int32_t num_values = 0;
  Encoding encoding = Encoding::Plain;
  Encoding definition_level_encoding = Encoding::Rle;
  Encoding repetition_level_encoding = Encoding::Rle;
};

struct DataPageHeaderV2 {
  std::int32_t num_values = 0;
  std::int32_t num_nulls = 0;
  std::int32_t num_rows = 0;
  Encoding encoding = Encoding::Plain;
  std::int32_t definition_levels_byte_length = 0;
  std::int32_t repetition_levels_byte_length = 0;
  bool is_compressed = true;
};

struct DictionaryPageHeader {
  std::int32_t num_values = 0;
  Encoding encoding = Encoding::Plain;
  bool is_sorted = false;
};

struct PageHeader {
  PageType type = PageType::DataPage;
  std::int32_t uncompressed_page_size = 0;
  std::int32_t compressed_page_size = 0;
  std::optional<DataPageHeader> data_page;
  std::optional<DictionaryPageHeader> dictionary_page;
  std::optional<DataPageHeaderV2> data_page_v2;
};

namespace detail {

/// The 4 bytes at the start and end of every (unencrypted) parquet file.
inline constexpr std::string_view magic = "PAR1";

/// Calls on_field(id, type) for every field of the struct at the reader's position.
template <class OnField>
void read_struct(ThriftReader& r, OnField&& on_field) {
  r.begin_struct();
  std::int16_t id;
  ThriftType t;
  while (r.next_field(id, t)) on_field(id, t);
  r.end_struct();
}

/// Records which field ids (1..63) a struct had, to check the required ones.
struct SeenFields {
  std::uint64_t mask = 0;
  void mark(std::int16_t id) {
    if (id > 0 && id < 64) mask |= std::uint64_t{1} << id;
  }
  void require(const ThriftReader& r, std::int16_t id, const char* field) const {
    if (!(mask & (std::uint64_t{1} << id))) r.fail(field, "required field is missing");
  }
};

inline std::int32_t read_i32_field(ThriftReader& r, ThriftType t, const char* field) {
  r.expect(t, ThriftType::I32, field);
  return r.read_i32(field);
}
/// An i32 enum field of parquet.thrift: values outside lo..hi (the enum's defined range) are an InputError, so a
/// corrupt byte cannot turn into a repetition type or codec no branch of the reader expects.
template <class Enum>
Enum read_enum_field(ThriftReader& r, ThriftType t, const char* field, std::int32_t lo, std::int32_t hi) {
  const std::int32_t v = read_i32_field(r, t, field);
  if (v < lo || v > hi)
    r.fail(field, std::to_string(v) + " is not a defined value (" + std::to_string(lo) + ".." + std::to_string(hi) + ")");
  return static_cast<Enum>(v);
}
inline std::int64_t read_i64_field(ThriftReader& r, ThriftType t, const char* field) {
  r.expect(t, ThriftType::I64, field);
  return r.read_i64(field);
}
inline std::string read_binary_field(ThriftReader& r, ThriftType t, const char* field) {
  r.expect(t, ThriftType::Binary, field);
  return r.read_binary(field);
}
inline bool read_bool_field(ThriftReader& r, ThriftType t, const char* field) { return r.field_bool(t, field); }

/// A list<E> field: checks the list and element types, then calls read_element() size times.
template <class ReadElement>
void read_list_field(ThriftReader& r, ThriftType t, ThriftType element, const char* field, ReadElement&& read_element) {
  r.expect(t, ThriftType::List, field);
  const ThriftReader::ListHeader h = r.read_list_header(field);
  if (h.element != element && h.size > 0) r.expect(h.element, element, field);
  for (std::size_t i = 0; i < h.size; ++i) read_element();
}

inline SchemaElement read_schema_element(ThriftReader& r) {
  SchemaElement e;
  SeenFields seen;
  read_struct(r, [&](std::int16_t id, ThriftType t) {
    seen.mark(id);
    switch (id) {
      case 1: e.type = read_enum_field<PhysicalType>(r, t, "SchemaElement.type", 0, 7); break;
      case 2: e.type_length = read_i32_field(r, t, "SchemaElement.type_length"); break;
      case 3: e.repetition = read_enum_field<Repetition>(r, t, "SchemaElement.repetition_type", 0, 2); break;
      case 4: e.name = read_binary_field(r, t, "SchemaElement.name"); break;
      case 5: e.num_children = read_i32_field(r, t, "SchemaElement.num_children"); break;
      case 6: e.converted_type = read_enum_field<std::int32_t>(r, t, "SchemaElement.converted_type", 0, 21); break;
      default: r.skip(t);
    }
  });
  seen.require(r, 4, "SchemaElement.name");
  return e;
}

inline ColumnMetaData read_column_metadata(ThriftReader& r) {
  ColumnMetaData m;
  SeenFields seen;
  read_struct(r, [&](std::int16_t id, ThriftType t) {
    seen.mark(id);
    switch (id) {
      case 1: m.type = read_enum_field<PhysicalType>(r, t, "ColumnMetaData.type", 0, 7); break;
      case 2:
        read_list_field(r, t, ThriftType::I32, "ColumnMetaData.encodings", [&] {
          m.encodings.push_back(static_cast<Encoding>(r.read_i32("ColumnMetaData.encodings")));
        });
        break;
      case 3:
        read_list_field(r, t, ThriftType::Binary, "ColumnMetaData.path_in_schema",
                        [&] { m.path_in_schema.push_back(r.read_binary("ColumnMetaData.path_in_schema")); });
        break;
      case 4: m.codec = read_enum_field<Codec>(r, t, "ColumnMetaData.codec", 0, 7); break;
      case 5: m.num_values = read_i64_field(r, t, "ColumnMetaData.num_values"); break;
      case 6: m.total_uncompressed_size = read_i64_field(r, t, "ColumnMetaData.total_uncompressed_size"); break;
      case 7: m.total_compressed_size = read_i64_field(r, t, "ColumnMetaData.total_compressed_size"); break;
      case 9: m.data_page_offset = read_i64_field(r, t, "ColumnMetaData.data_page_offset"); break;
      case 11: m.dictionary_page_offset = read_i64_field(r, t, "ColumnMetaData.dictionary_page_offset"); break;
      default: r.skip(t);
    }
  });
  seen.require(r, 1, "ColumnMetaData.type");
  seen.require(r, 3, "ColumnMetaData.path_in_schema");
  seen.require(r, 4, "ColumnMetaData.codec");
  seen.require(r, 5, "ColumnMetaData.num_values");
  seen.require(r, 7, "ColumnMetaData.total_compressed_size");
  seen.require(r, 9, "ColumnMetaData.data_page_offset");
  return m;
}

inline ColumnChunk read_column_chunk(ThriftReader& r) {
  ColumnChunk c;
  read_struct(r, [&](std::int16_t id, ThriftType t) {
    switch (id) {
      case 1: c.file_path = read_binary_field(r, t, "ColumnChunk.file_path"); break;
      case 2: c.file_offset = read_i64_field(r, t, "ColumnChunk.file_offset"); break;
      case 3:
        r.expect(t, ThriftType::Struct, "ColumnChunk.meta_data");
        c.meta_data = read_column_metadata(r);
        break;
      default: r.skip(t);
    }
  });
  return c;
}

inline RowGroup read_row_group(ThriftReader& r) {
  RowGroup g;
  SeenFields seen;
  read_struct(r, [&](std::int16_t id, ThriftType t) {
    seen.mark(id);
    switch (id) {
      case 1:
        read_list_field(r, t, ThriftType::Struct, "RowGroup.columns", [&] { g.columns.push_back(read_column_chunk(r)); });
        break;
      case 2: g.total_byte_size = read_i64_field(r, t, "RowGroup.total_byte_size"); break;
      case 3: g.num_rows = read_i64_field(r, t, "RowGroup.num_rows"); break;
      default: r.skip(t);
    }
  });
  seen.require(r, 1, "RowGroup.columns");
  seen.require(r, 3, "RowGroup.num_rows");
  return g;
}

inline KeyValue read_key_value(ThriftReader& r) {
  KeyValue kv;
  read_struct(r, [&](std::int16_t id, ThriftType t) {
    switch (id) {
      case 1: kv.key = read_binary_field(r, t, "KeyValue.key"); break;
      case 2: kv.value = read_binary_field(r, t, "KeyValue.value"); break;
      default: r.skip(t);
    }
  });
  return kv;
}

}  // namespace detail

/// Decodes a FileMetaData struct at the reader's position.
DYNGRAPH_DECL FileMetaData read_file_metadata(ThriftReader& r)
#if DYNGRAPH_FUNCTION_BODIES
{
  using namespace detail;
  FileMetaData f;
  SeenFields seen;
  read_struct(r, [&](std::int16_t id, ThriftType t) {
    seen.mark(id);
    switch (id) {
      case 1: f.version = read_i32_field(r, t, "FileMetaData.version"); break;
      case 2:
        read_list_field(r, t, ThriftType::Struct, "FileMetaData.schema",
                        [&] { f.schema.push_back(read_schema_element(r)); });
        break;
      case 3: f.num_rows = read_i64_field(r, t, "FileMetaData.num_rows"); break;
      case 4:
        read_list_field(r, t, ThriftType::Struct, "FileMetaData.row_groups",
                        [&] { f.row_groups.push_back(read_row_group(r)); });
        break;
      case 5:
        read_list_field(r, t, ThriftType::Struct, "FileMetaData.key_value_metadata",
                        [&] { f.key_value_metadata.push_back(read_key_value(r)); });
        break;
      case 6: f.created_by = read_binary_field(r, t, "FileMetaData.created_by"); break;
      default: r.skip(t);
    }
  });
  seen.require(r, 2, "FileMetaData.schema");
  seen.require(r, 3, "FileMetaData.num_rows");
  seen.require(r, 4, "FileMetaData.row_groups");
  return f;
}
#else
;
#endif

/// Decodes a PageHeader struct at the reader's position.
DYNGRAPH_DECL PageHeader read_page_header(ThriftReader& r)
#if DYNGRAPH_FUNCTION_BODIES
{
  using namespace detail;
  PageHeader h;
  SeenFields seen;
  read_struct(r, [&](std::int16_t id, ThriftType t) {
    seen.mark(id);
    switch (id) {
      case 1: h.type = read_enum_field<PageType>(r, t, "PageHeader.type", 0, 3); break;
      case 2: h.uncompressed_page_size = read_i32_field(r, t, "PageHeader.uncompressed_page_size"); break;
      case 3: h.compressed_page_size = read_i32_field(r, t, "PageHeader.compressed_page_size"); break;
      case 5: {
        r.expect(t, ThriftType::Struct, "PageHeader.data_page_header");
        DataPageHeader d;
        SeenFields s;
        read_struct(r, [&](std::int16_t fid, ThriftType ft) {
          s.mark(fid);
          switch (fid) {
            case 1: d.num_values = read_i32_field(r, ft, "DataPageHeader.num_values"); break;
            case 2: d.encoding = read_enum_field<Encoding>(r, ft, "DataPageHeader.encoding", 0, 9); break;
            case 3:
              d.definition_level_encoding =
                  read_enum_field<Encoding>(r, ft, "DataPageHeader.definition_level_encoding", 0, 9);
              break;
            case 4:
              d.repetition_level_encoding =
                  read_enum_field<Encoding>(r, ft, "DataPageHeader.repetition_level_encoding", 0, 9);
              break;
            default: r.skip(ft);
          }
        });
        s.require(r, 1, "DataPageHeader.num_values");
        s.require(r, 2, "DataPageHeader.encoding");
        h.data_page = d;
        break;
      }
      case 7: {
        r.expect(t, ThriftType::Struct, "PageHeader.dictionary_page_header");
        DictionaryPageHeader d;
        SeenFields s;
        read_struct(r, [&](std::int16_t fid, ThriftType ft) {
          s.mark(fid);
          switch (fid) {
            case 1: d.num_values = read_i32_field(r, ft, "DictionaryPageHeader.num_values"); break;
            case 2: d.encoding = read_enum_field<Encoding>(r, ft, "DictionaryPageHeader.encoding", 0, 9); break;
            case 3: d.is_sorted = read_bool_field(r, ft, "DictionaryPageHeader.is_sorted"); break;
            default: r.skip(ft);
          }
        });
        s.require(r, 1, "DictionaryPageHeader.num_values");
        h.dictionary_page = d;
        break;
      }
      case 8: {
        r.expect(t, ThriftType::Struct, "PageHeader.data_page_header_v2");
        DataPageHeaderV2 d;
        SeenFields s;
        read_struct(r, [&](std::int16_t fid, ThriftType ft) {
          s.mark(fid);
          switch (fid) {
            case 1: d.num_values = read_i32_field(r, ft, "DataPageHeaderV2.num_values"); break;
            case 2: d.num_nulls = read_i32_field(r, ft, "DataPageHeaderV2.num_nulls"); break;
            case 3: d.num_rows = read_i32_field(r, ft, "DataPageHeaderV2.num_rows"); break;
            case 4: d.encoding = read_enum_field<Encoding>(r, ft, "DataPageHeaderV2.encoding", 0, 9); break;
            case 5:
              d.definition_levels_byte_length = read_i32_field(r, ft, "DataPageHeaderV2.definition_levels_byte_length");
              break;
            case 6:
              d.repetition_levels_byte_length = read_i32_field(r, ft, "DataPageHeaderV2.repetition_levels_byte_length");
              break;
            case 7: d.is_compressed = read_bool_field(r, ft, "DataPageHeaderV2.is_compressed"); break;
            default: r.skip(ft);
          }
        });
        for (std::int16_t fid = 1; fid <= 6; ++fid) s.require(r, fid, "DataPageHeaderV2 (fields 1-6)");
        h.data_page_v2 = d;
        break;
      }
      default: r.skip(t);
    }
  });
  seen.require(r, 1, "PageHeader.type");
  seen.require(r, 2, "PageHeader.uncompressed_page_size");
  seen.require(r, 3, "PageHeader.compressed_page_size");
  return h;
}
#else
;
#endif

/// Encodes a FileMetaData struct (the fields above; optional ones only when set).
DYNGRAPH_DECL void write_file_metadata(ThriftWriter& w, const FileMetaData& f)
#if DYNGRAPH_FUNCTION_BODIES
{
  w.begin_struct();
  w.field_i32(1, f.version);
  w.field_header(2, ThriftType::List);
  w.list_header(f.schema.size(), ThriftType::Struct);
  for (const SchemaElement& e : f.schema) {
    w.begin_struct();
    if (e.type) w.field_i32(1, static_cast<std::int32_t>(*e.type));
    if (e.type == PhysicalType::FixedLenByteArray) w.field_i32(2, e.type_length);
    if (e.repetition) w.field_i32(3, static_cast<std::int32_t>(*e.repetition));
    w.field_binary(4, e.name);
    if (e.num_children > 0) w.field_i32(5, e.num_children);
    if (e.converted_type) w.field_i32(6, *e.converted_type);
    w.end_struct();
  }
  w.field_i64(3, f.num_rows);
  w.field_header(4, ThriftType::List);
  w.list_header(f.row_groups.size(), ThriftType::Struct);
  for (const RowGroup& g : f.row_groups) {
    w.begin_struct();
    w.field_header(1, ThriftType::List);
    w.list_header(g.columns.size(), ThriftType::Struct);
    for (const ColumnChunk& c : g.columns) {
      w.begin_struct();
      w.field_i64(2, c.file_offset);
      if (c.meta_data) {
        const ColumnMetaData& m = *c.meta_data;
        w.begin_struct_field(3);
        w.field_i32(1, static_cast<std::int32_t>(m.type));
        w.field_header(2, ThriftType::List);
        w.list_header(m.encodings.size(), ThriftType::I32);
        for (Encoding e : m.encodings) w.write_zigzag(static_cast<std::int32_t>(e));
        w.field_header(3, ThriftType::List);
        w.list_header(m.path_in_schema.size(), ThriftType::Binary);
        for (const std::string& p : m.path_in_schema) w.write_binary(p);
        w.field_i32(4, static_cast<std::int32_t>(m.codec));
        w.field_i64(5, m.num_values);
        w.field_i64(6, m.total_uncompressed_size);
        w.field_i64(7, m.total_compressed_size);
        w.field_i64(9, m.data_page_offset);
        if (m.dictionary_page_offset) w.field_i64(11, *m.dictionary_page_offset);
        w.end_struct();
      }
      w.end_struct();
    }
    w.field_i64(2, g.total_byte_size);
    w.field_i64(3, g.num_rows);
    w.end_struct();
  }
  if (!f.key_value_metadata.empty()) {
    w.field_header(5, ThriftType::List);
    w.list_header(f.key_value_metadata.size(), ThriftType::Struct);
    for (const KeyValue& kv : f.key_value_metadata) {
      w.begin_struct();
      w.field_binary(1, kv.key);
      if (kv.value) w.field_binary(2, *kv.value);
      w.end_struct();
    }
  }
  if (!f.created_by.empty()) w.field_binary(6, f.created_by);
  w.end_struct();
}
#else
;
#endif

/// Encodes a PageHeader struct with whichever of its sub-headers is set.
DYNGRAPH_DECL void write_page_header(ThriftWriter& w, const PageHeader& h)
#if DYNGRAPH_FUNCTION_BODIES
{
  w.begin_struct();
  w.field_i32(1, static_cast<std::int32_t>(h.type));
  w.field_i32(2, h.uncompressed_page_size);
  w.field_i32(3, h.compressed_page_size);
  if (h.data_page) {
    const DataPageHeader& d = *h.data_page;
    w.begin_struct_field(5);
    w.field_i32(1, d.num_values);
    w.field_i32(2, static_cast<std::int32_t>(d.encoding));
    w.field_i32(3, static_cast<std::int32_t>(d.definition_level_encoding));
    w.field_i32(4, static_cast<std::int32_t>(d.repetition_level_encoding));
    w.end_struct();
  }
  if (h.dictionary_page) {
    const DictionaryPageHeader& d = *h.dictionary_page;
    w.begin_struct_field(7);
    w.field_i32(1, d.num_values);
    w.field_i32(2, static_cast<std::int32_t>(d.encoding));
    w.field_bool(3, d.is_sorted);
    w.end_struct();
  }
  if (h.data_page_v2) {
    const DataPageHeaderV2& d = *h.data_page_v2;
    w.begin_struct_field(8);
    w.field_i32(1, d.num_values);
    w.field_i32(2, d.num_nulls);
    w.field_i32(3, d.num_rows);
    w.field_i32(4, static_cast<std::int32_t>(d.encoding));
    w.field_i32(5, d.definition_levels_byte_length);
    w.field_i32(6, d.repetition_levels_byte_length);
    w.field_bool(7, d.is_compressed);
    w.end_struct();
  }
  w.end_struct();
}
#else
;
#endif

}  // namespace dyngraph::forecast::parquet
