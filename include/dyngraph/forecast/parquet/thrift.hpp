#pragma once
/// \file
/// Thrift compact protocol, the encoding of parquet's footer and page headers: a bounds-checked reader that
/// can skip any field it does not know, and a writer for the parquet writer.
///
/// Wire format (thrift's compact protocol spec): integers are zigzag ULEB128 varints, doubles 8 bytes little
/// endian, binaries a varint length and the bytes. A field header is one byte `delta << 4 | type` (delta = id
/// minus the previous id of the same struct, 1..15), or `type` followed by the id as a zigzag varint when the
/// delta does not fit. A struct ends with a 0 byte. Booleans in fields live in the type nibble (1 true, 2
/// false); in lists they take one byte each. A list header is `size << 4 | element type`, with size 15 meaning
/// "the size follows as a varint". A map is a varint size and, if non-empty, one byte `key type << 4 | value type`.
///
/// Thread safety: a reader or writer object is not shared between threads; distinct objects are independent.

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "dyngraph/util/error.hpp"

namespace dyngraph::forecast::parquet {

/// Compact protocol type ids.
enum class ThriftType : std::uint8_t {
  Stop = 0,
  BoolTrue = 1,
  BoolFalse = 2,
  Byte = 3,
  I16 = 4,
  I32 = 5,
  I64 = 6,
  Double = 7,
  Binary = 8,
  List = 9,
  Set = 10,
  Map = 11,
  Struct = 12,
};

/// Reads compact-protocol values from a byte range it does not own (the range must outlive the reader).
/// Every read is bounds checked; malformed input throws InputError naming `file`, the absolute byte offset
/// (`base_offset` + position in the range) and the field being decoded.
class ThriftReader {
public:
  /// Structs nested deeper than this are rejected (protects the stack against corrupt input).
  static constexpr int max_depth = 32;

  ThriftReader(const std::uint8_t* data, std::size_t size, std::string file, std::uint64_t base_offset)
      : data_(data), size_(size), file_(std::move(file)), base_(base_offset) {}

  /// Bytes consumed so far.
  std::size_t position() const { return pos_; }
  /// Absolute file offset of the next byte.
  std::uint64_t offset() const { return base_ + pos_; }
  const std::string& file() const { return file_; }

  /// Throws InputError at the current offset.
  [[noreturn]] void fail(const std::string& field, const std::string& problem) const {
    throw InputError(file_, InputError::Location::at_byte(offset()), field, problem);
  }

  /// Enters a struct (field ids restart at 0).
  void begin_struct() {
    if (static_cast<int>(last_ids_.size()) >= max_depth)
      fail("thrift struct", "nesting deeper than " + std::to_string(max_depth) + " levels");
    last_ids_.push_back(0);
  }
  /// Leaves the struct entered last (call after next_field returned false).
  void end_struct() { last_ids_.pop_back(); }

  /// Reads the next field header of the current struct. Returns false at the struct's stop byte.
  bool next_field(std::int16_t& id, ThriftType& type) {
    const std::uint8_t b = read_byte("field header");
    if (b == 0) return false;
    const int t = b & 0x0f;
    if (t > static_cast<int>(ThriftType::Struct)) fail("field header", "unknown compact type " + std::to_string(t));
    type = static_cast<ThriftType>(t);
    const int delta = b >> 4;
    if (delta != 0) {
      id = static_cast<std::int16_t>(last_ids_.back() + delta);
    } else {
      const std::int64_t v = read_zigzag("field id");
      if (v < -32768 || v > 32767) fail("field id", "value " + std::to_string(v) + " does not fit in i16");
      id = static_cast<std::int16_t>(v);
    }
    last_ids_.back() = id;
    return true;
  }

  std::uint8_t read_byte(const char* field) {
    if (pos_ >= size_) fail(field, "unexpected end of thrift data");
    return data_[pos_++];
  }

  /// ULEB128 varint of at most 10 bytes.
  std::uint64_t read_varint(const char* field) {
    std::uint64_t v = 0;
    for (int shift = 0; shift < 70; shift += 7) {
      const std::uint8_t b = read_byte(field);
      if (shift == 63 && b > 1) fail(field, "varint overflows 64 bits");
      v |= static_cast<std::uint64_t>(b & 0x7f) << shift;
      if (!(b & 0x80)) return v;
    }
    fail(field, "varint longer than 10 bytes");
  }
  std::int64_t read_zigzag(const char* field) {
    const std::uint64_t u = read_varint(field);
    return static_cast<std::int64_t>(u >> 1) ^ -static_cast<std::int64_t>(u & 1);
  }
  std::int32_t read_i32(const char* field) {
    const std::int64_t v = read_zigzag(field);
    if (v < INT32_MIN || v > INT32_MAX) fail(field, "value " + std::to_string(v) + " does not fit in i32");
    return static_cast<std::int32_t>(v);
  }
  std::int64_t read_i64(const char* field) { return read_zigzag(field); }
  double read_double(const char* field) {
    if (size_ - pos_ < 8) fail(field, "unexpected end of thrift data in a double");
    double d;
    std::memcpy(&d, data_ + pos_, 8);
    pos_ += 8;
    return d;
  }
  std::string read_binary(const char* field) {
    const std::uint64_t n = read_varint(field);
    if (n > size_ - pos_)
      fail(field, "binary of " + std::to_string(n) + " bytes runs past the end of the thrift data");
    std::string s(reinterpret_cast<const char*>(data_ + pos_), static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
    return s;
  }
  /// A boolean field's value (carried by its type nibble).
  bool field_bool(ThriftType type, const char* field) {
    if (type == ThriftType::BoolTrue) return true;
    if (type == ThriftType::BoolFalse) return false;
    fail(field, "expected a bool field, got compact type " + std::to_string(static_cast<int>(type)));
  }

  /// A list or set header. The size is checked against the bytes left (every element takes at least one).
  struct ListHeader {
    std::size_t size = 0;
    ThriftType element = ThriftType::Stop;
  };
  ListHeader read_list_header(const char* field) {
    const std::uint8_t b = read_byte(field);
    ListHeader h;
    std::uint64_t n = b >> 4;
    if (n == 15) n = read_varint(field);
    const int t = b & 0x0f;
    if (t > static_cast<int>(ThriftType::Struct) || t == 0)
      fail(field, "unknown list element type " + std::to_string(t));
    if (n > size_ - pos_) fail(field, "list of " + std::to_string(n) + " elements is longer than the data left");
    h.size = static_cast<std::size_t>(n);
    h.element = static_cast<ThriftType>(t);
    return h;
  }

  /// Throws unless `got == want`; names the field and both types.
  void expect(ThriftType got, ThriftType want, const char* field) const {
    if (got != want)
      fail(field, "expected compact type " + std::to_string(static_cast<int>(want)) + ", got " +
                      std::to_string(static_cast<int>(got)));
  }

  /// Skips one value of the given type (a whole struct, list, set or map included).
  void skip(ThriftType type, int depth = 0) {
    if (depth > max_depth) fail("thrift value", "nesting deeper than " + std::to_string(max_depth) + " levels");
    switch (type) {
      case ThriftType::BoolTrue:
      case ThriftType::BoolFalse: return;  // field bools carry no payload
      case ThriftType::Byte: read_byte("skipped byte"); return;
      case ThriftType::I16:
      case ThriftType::I32:
      case ThriftType::I64: read_varint("skipped integer"); return;
      case ThriftType::Double: read_double("skipped double"); return;
      case ThriftType::Binary: {
        const std::uint64_t n = read_varint("skipped binary");
        if (n > size_ - pos_) fail("skipped binary", "length " + std::to_string(n) + " runs past the end of the data");
        pos_ += static_cast<std::size_t>(n);
        return;
      }
      case ThriftType::List:
      case ThriftType::Set: {
        const ListHeader h = read_list_header("skipped list");
        for (std::size_t i = 0; i < h.size; ++i) skip_element(h.element, depth + 1);
        return;
      }
      case ThriftType::Map: {
        const std::uint64_t n = read_varint("skipped map");
        if (n == 0) return;
        if (n > size_ - pos_) fail("skipped map", "map of " + std::to_string(n) + " entries is longer than the data left");
        const std::uint8_t kv = read_byte("skipped map");
        const int kt = kv >> 4, vt = kv & 0x0f;
        if (kt == 0 || vt == 0 || kt > 12 || vt > 12) fail("skipped map", "unknown map key/value type");
        for (std::uint64_t i = 0; i < n; ++i) {
          skip_element(static_cast<ThriftType>(kt), depth + 1);
          skip_element(static_cast<ThriftType>(vt), depth + 1);
        }
        return;
      }
      case ThriftType::Struct: {
        begin_struct();
        std::int16_t id;
        ThriftType t;
        while (next_field(id, t)) skip(t, depth + 1);
        end_struct();
        return;
      }
      case ThriftType::Stop: fail("thrift value", "unexpected stop type");
    }
  }

  /// Reads a boolean list or set element (one byte, 1 = true).
  bool read_bool_element(const char* field) { return read_byte(field) == 1; }

private:
  // List/map elements: booleans take one byte, everything else is encoded as in a field.
  void skip_element(ThriftType type, int depth) {
    if (type == ThriftType::BoolTrue || type == ThriftType::BoolFalse)
      read_byte("skipped bool");
    else
      skip(type, depth);
  }

  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
  std::string file_;
  std::uint64_t base_;
  std::vector<std::int16_t> last_ids_;
};

/// Appends compact-protocol values to a byte string. Field ids must increase within a struct for the short
/// header form; any other order falls back to the long form.
class ThriftWriter {
public:
  std::string& bytes() { return out_; }

  void begin_struct() { last_ids_.push_back(0); }
  /// Writes the stop byte and leaves the struct.
  void end_struct() {
    out_.push_back('\0');
    last_ids_.pop_back();
  }
  void field_header(std::int16_t id, ThriftType type) {
    const int delta = id - last_ids_.back();
    if (delta > 0 && delta <= 15) {
      out_.push_back(static_cast<char>((delta << 4) | static_cast<int>(type)));
    } else {
      out_.push_back(static_cast<char>(type));
      write_zigzag(id);
    }
    last_ids_.back() = id;
  }
  void write_varint(std::uint64_t v) {
    while (v >= 0x80) {
      out_.push_back(static_cast<char>((v & 0x7f) | 0x80));
      v >>= 7;
    }
    out_.push_back(static_cast<char>(v));
  }
  void write_zigzag(std::int64_t v) {
    write_varint((static_cast<std::uint64_t>(v) << 1) ^ static_cast<std::uint64_t>(v >> 63));
  }
  void write_binary(std::string_view s) {
    write_varint(s.size());
    out_.append(s);
  }
  void list_header(std::size_t size, ThriftType element) {
    if (size < 15) {
      out_.push_back(static_cast<char>((size << 4) | static_cast<int>(element)));
    } else {
      out_.push_back(static_cast<char>(0xf0 | static_cast<int>(element)));
      write_varint(size);
    }
  }

  void field_i32(std::int16_t id, std::int32_t v) {
    field_header(id, ThriftType::I32);
    write_zigzag(v);
  }
  void field_i64(std::int16_t id, std::int64_t v) {
    field_header(id, ThriftType::I64);
    write_zigzag(v);
  }
  void field_bool(std::int16_t id, bool v) { field_header(id, v ? ThriftType::BoolTrue : ThriftType::BoolFalse); }
  void field_binary(std::int16_t id, std::string_view s) {
    field_header(id, ThriftType::Binary);
    write_binary(s);
  }
  /// Field header of a struct-valued field, then enters the struct.
  void begin_struct_field(std::int16_t id) {
    field_header(id, ThriftType::Struct);
    begin_struct();
  }

private:
  std::string out_;
  std::vector<std::int16_t> last_ids_;
};

}  // namespace dyngraph::forecast::parquet
