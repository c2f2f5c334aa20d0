#pragma once
/// \file
/// Reading and writing the safetensors format (the tensor file of the Hugging Face `safetensors` project):
///
///     bytes 0..7        N, the header length, unsigned 64-bit little-endian
///     bytes 8..8+N-1    a UTF-8 JSON object, maybe padded with spaces:
///                       { "NAME": {"dtype": "F32", "shape": [2, 3], "data_offsets": [BEGIN, END]}, ...,
///                         "__metadata__": {"KEY": "VALUE", ...} }          (metadata optional, strings only)
///     bytes 8+N..       the data buffer; tensor NAME is bytes [BEGIN, END) of it, row-major, little-endian
///
/// Supported dtypes: F32, F64, I64. Any other dtype throws UnsupportedError naming the tensor. The reader
/// checks everything before it touches the data (header length against the file, JSON syntax, field types,
/// shape x dtype size against the offsets, offsets inside the buffer, no overlaps, no holes, no trailing bytes)
/// and reports bad input as an InputError naming the file, the byte offset, and the tensor. It never reads
/// out of bounds. Needs a little-endian host (static_assert).
///
/// Thread safety: all functions are reentrant; a TensorFile is a plain value (no shared state).

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "dyngraph/util/atomic_file.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/input_file.hpp"
#include "dyngraph/util/json_input.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph::io {

static_assert(std::endian::native == std::endian::little, "dyngraph::io reads and writes little-endian data");

/// Element types dyngraph reads and writes.
enum class DType { F32, F64, I64 };

/// The safetensors spelling of a dtype ("F32", "F64", "I64").
inline std::string_view dtype_name(DType d) {
  switch (d) {
    case DType::F32:
      return "F32";
    case DType::F64:
      return "F64";
    case DType::I64:
      return "I64";
  }
  return "?";
}

/// Bytes per element.
inline std::size_t dtype_size(DType d) { return d == DType::F32 ? 4 : 8; }

/// The DType of a C++ element type (float, double, std::int64_t).
template <class T>
constexpr DType dtype_of() {
  if constexpr (std::is_same_v<T, float>)
    return DType::F32;
  else if constexpr (std::is_same_v<T, double>)
    return DType::F64;
  else {
    static_assert(std::is_same_v<T, std::int64_t>, "safetensors elements are float, double or std::int64_t");
    return DType::I64;
  }
}

namespace detail {

/// The element count of `shape`, or nullopt if a dimension is negative or the product of its non-zero
/// dimensions exceeds 2^60 elements (so every partial product, such as Tensor::to_matrix's column count, and
/// the byte count fit in int64 even when another dimension is 0).
inline std::optional<std::uint64_t> element_count(const std::vector<std::int64_t>& shape) {
  constexpr std::uint64_t limit = std::uint64_t{1} << 60;
  std::uint64_t nonzero = 1;
  bool empty = false;
  for (const std::int64_t d : shape) {
    if (d < 0) return std::nullopt;
    if (d == 0) {
      empty = true;
      continue;
    }
    if (nonzero > limit / static_cast<std::uint64_t>(d)) return std::nullopt;
    nonzero *= static_cast<std::uint64_t>(d);
  }
  return empty ? 0 : nonzero;
}

}  // namespace detail

/// One tensor: dtype, shape (empty = a scalar) and the raw row-major little-endian bytes.
/// Invariant: bytes().size() == num_elements() * dtype_size(dtype()).
class Tensor {
public:
  Tensor() = default;

  /// Takes ownership of raw bytes. Throws dyngraph::Error if a dimension is negative, the shape is too large
  /// (detail::element_count) or the byte count does not match shape x dtype size.
  Tensor(DType dtype, std::vector<std::int64_t> shape, std::vector<std::byte> bytes)
      : dtype_(dtype), shape_(std::move(shape)), bytes_(std::move(bytes)) {
    const std::optional<std::uint64_t> n = detail::element_count(shape_);
    if (!n) throw Error("safetensors: negative dimension or more than 2^60 elements in a tensor shape");
    if (*n * dtype_size(dtype_) != bytes_.size())
      throw Error("safetensors: " + std::to_string(bytes_.size()) + " bytes do not match the shape (" +
                  std::to_string(*n) + " elements of " + std::string(dtype_name(dtype_)) + ")");
  }

  /// A tensor of the given shape holding a copy of `values` (row-major). Throws if the sizes disagree.
  template <class T>
  static Tensor from_values(std::vector<std::int64_t> shape, std::span<const T> values) {
    std::vector<std::byte> raw(values.size_bytes());
    if (!raw.empty()) std::memcpy(raw.data(), values.data(), raw.size());
    return Tensor(dtype_of<T>(), std::move(shape), std::move(raw));
  }

  /// A rows x cols tensor holding a copy of `m`.
  template <class T>
  static Tensor from_matrix(const RowMatrix<T>& m) {
    return from_values<T>({static_cast<std::int64_t>(m.rows()), static_cast<std::int64_t>(m.cols())},
                          std::span<const T>(m.data(), static_cast<std::size_t>(m.size())));
  }

  DType dtype() const { return dtype_; }
  const std::vector<std::int64_t>& shape() const { return shape_; }
  std::int64_t num_elements() const { return static_cast<std::int64_t>(bytes_.size() / dtype_size(dtype_)); }
  std::span<const std::byte> bytes() const { return bytes_; }

  /// A copy of the elements in row-major order. Throws dyngraph::Error if T is not the stored dtype (no
  /// silent conversion).
  template <class T>
  std::vector<T> values() const {
    check_dtype(dtype_of<T>());
    std::vector<T> out(bytes_.size() / sizeof(T));
    if (!out.empty()) std::memcpy(out.data(), bytes_.data(), bytes_.size());
    return out;
  }

  /// The elements as a matrix: a 2-D tensor as rows x cols, a 1-D tensor of n as n x 1, a scalar as 1 x 1, a
  /// higher-rank tensor as shape[0] x (product of the rest). Throws dyngraph::Error on a dtype mismatch.
  template <class T>
  RowMatrix<T> to_matrix() const {
    check_dtype(dtype_of<T>());
    const Index rows = shape_.empty() ? 1 : shape_[0];
    Index cols = 1;
    for (std::size_t i = 1; i < shape_.size(); ++i) cols *= shape_[i];
    RowMatrix<T> m(rows, cols);
    if (m.size() > 0) std::memcpy(m.data(), bytes_.data(), bytes_.size());
    return m;
  }

private:
  void check_dtype(DType want) const {
    if (want != dtype_)
      throw Error("safetensors: tensor has dtype " + std::string(dtype_name(dtype_)) + ", requested " +
                  std::string(dtype_name(want)));
  }

  DType dtype_ = DType::F32;
  std::vector<std::int64_t> shape_;
  std::vector<std::byte> bytes_;
};

/// The contents of one safetensors file: tensors by name and the string metadata (`__metadata__`).
struct TensorFile {
  std::map<std::string, Tensor> tensors;
  std::map<std::string, std::string> metadata;
  /// Where the contents came from (a path, or a label); used in error messages only.
  std::string source;

  /// The named tensor. Throws InputError naming the source and the tensor if it is absent.
  const Tensor& at(const std::string& name) const {
    const auto it = tensors.find(name);
    if (it == tensors.end())
      throw InputError(source, InputError::Location::none(), "tensor '" + name + "'", "not in the file");
    return it->second;
  }

  /// The named tensor as a matrix (see Tensor::to_matrix). Throws InputError if it is absent or has another
  /// dtype than T.
  template <class T>
  RowMatrix<T> matrix(const std::string& name) const {
    const Tensor& t = at(name);
    if (t.dtype() != dtype_of<T>())
      throw InputError(
          source, InputError::Location::none(), "tensor '" + name + "'",
          "dtype is " + std::string(dtype_name(t.dtype())) + ", expected " + std::string(dtype_name(dtype_of<T>())));
    return t.to_matrix<T>();
  }

  /// The metadata value of `key`. Throws InputError naming the source and key if it is absent.
  const std::string& meta(const std::string& key) const {
    const auto it = metadata.find(key);
    if (it == metadata.end())
      throw InputError(source, InputError::Location::none(), "__metadata__ '" + key + "'", "not in the file");
    return it->second;
  }
};

namespace detail {

/// Largest header the reader accepts (the reference implementation uses the same 100 MB limit).
inline constexpr std::uint64_t max_safetensors_header_bytes = 100'000'000;

DYNGRAPH_DECL std::string shape_string(const std::vector<std::int64_t>& shape)
#if DYNGRAPH_FUNCTION_BODIES
{
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}
#else
;
#endif

[[noreturn]] inline void throw_input_error(const std::string& source, std::uint64_t byte, std::string field,
                                           std::string problem) {
  throw InputError(source, InputError::Location::at_byte(byte), std::move(field), std::move(problem));
}

/// A non-negative JSON integer that fits in uint64, or nullopt.
inline std::optional<std::uint64_t> json_unsigned(const nlohmann::json& v) {
  if (v.is_number_unsigned()) return v.get<std::uint64_t>();
  if (v.is_number_integer() && v.get<std::int64_t>() >= 0) return static_cast<std::uint64_t>(v.get<std::int64_t>());
  return std::nullopt;
}

}  // namespace detail

/// The complete file image of `file` (header + data). Tensors are laid out by descending element size, then
/// by name, so every tensor is aligned to its element size; the header is space-padded to a multiple of 8.
/// Metadata is written only when non-empty.
DYNGRAPH_DECL std::string encode_safetensors(const TensorFile& file)
#if DYNGRAPH_FUNCTION_BODIES
{
  std::vector<const std::pair<const std::string, Tensor>*> order;
  for (const auto& kv : file.tensors) order.push_back(&kv);
  std::stable_sort(order.begin(), order.end(),
                   [](auto* a, auto* b) { return dtype_size(a->second.dtype()) > dtype_size(b->second.dtype()); });
  nlohmann::json header = nlohmann::json::object();
  std::uint64_t offset = 0;
  for (const auto* kv : order) {
    const Tensor& t = kv->second;
    if (kv->first == "__metadata__") throw Error("safetensors: '__metadata__' is reserved, not a tensor name");
    header[kv->first] = {{"dtype", std::string(dtype_name(t.dtype()))},
                         {"shape", t.shape()},
                         {"data_offsets", {offset, offset + t.bytes().size()}}};
    offset += t.bytes().size();
  }
  if (!file.metadata.empty()) header["__metadata__"] = file.metadata;
  std::string json = header.dump();
  json.append((8 - json.size() % 8) % 8, ' ');
  std::string out;
  out.reserve(8 + json.size() + offset);
  const std::uint64_t n = json.size();
  for (int b = 0; b < 8; ++b) out.push_back(static_cast<char>((n >> (8 * b)) & 0xFF));
  out += json;
  for (const auto* kv : order) {
    const auto bytes = kv->second.bytes();
    out.append(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  }
  return out;
}
#else
;
#endif

/// Parses a complete file image. `source` names the input in error messages. Throws InputError (or its
/// subclass UnsupportedError for a dtype other than F32/F64/I64) on any malformed input; see the file comment.
DYNGRAPH_DECL TensorFile decode_safetensors(std::string_view image, std::string source)
#if DYNGRAPH_FUNCTION_BODIES
{
  using Loc = InputError::Location;
  auto fail = [&source](std::uint64_t byte, std::string field, std::string problem) {
    detail::throw_input_error(source, byte, std::move(field), std::move(problem));
  };
  if (image.size() < 8)
    fail(
        0, "header length",
        "file has " + std::to_string(image.size()) + " bytes, too short for the 8-byte header length (truncated file)");
  std::uint64_t n = 0;
  for (int b = 0; b < 8; ++b) n |= static_cast<std::uint64_t>(static_cast<unsigned char>(image[b])) << (8 * b);
  const std::uint64_t after = image.size() - 8;
  if (n > after)
    fail(0, "header length",
         "header length " + std::to_string(n) + " exceeds the " + std::to_string(after) +
             " bytes after the length field (truncated or corrupt file)");
  if (n > detail::max_safetensors_header_bytes)
    fail(0, "header length",
         "header length " + std::to_string(n) + " exceeds the limit of " +
             std::to_string(detail::max_safetensors_header_bytes) + " bytes");
  const std::string_view text = image.substr(8, n);
  if (text.empty() || text.front() != '{') fail(8, "header", "expected a JSON object starting with '{'");
  const nlohmann::json header = parse_json_input(text, source, 8, "header");
  if (!header.is_object()) fail(8, "header", "expected a JSON object");

  TensorFile file;
  file.source = source;
  const std::uint64_t data_start = 8 + n;
  const std::uint64_t data_size = image.size() - data_start;
  struct Entry {
    std::string name;
    DType dtype;
    std::vector<std::int64_t> shape;
    std::uint64_t begin, end;
  };
  std::vector<Entry> entries;
  for (const auto& [name, info] : header.items()) {
    if (name == "__metadata__") {
      if (!info.is_object()) fail(8, "__metadata__", "expected an object of string values");
      for (const auto& [k, v] : info.items()) {
        if (!v.is_string()) fail(8, "__metadata__ '" + k + "'", "expected a string value");
        file.metadata[k] = v.get<std::string>();
      }
      continue;
    }
    const std::string field = "tensor '" + name + "'";
    if (!info.is_object()) fail(8, field, "expected an object with dtype, shape and data_offsets");
    for (const auto& [k, v] : info.items())
      if (k != "dtype" && k != "shape" && k != "data_offsets") fail(8, field, "unexpected key '" + k + "'");
    if (!info.contains("dtype") || !info["dtype"].is_string()) fail(8, field, "missing string field 'dtype'");
    const std::string dt = info["dtype"].get<std::string>();
    Entry e{name, DType::F32, {}, 0, 0};
    if (dt == "F32")
      e.dtype = DType::F32;
    else if (dt == "F64")
      e.dtype = DType::F64;
    else if (dt == "I64")
      e.dtype = DType::I64;
    else
      throw UnsupportedError(source, Loc::at_byte(8), field,
                             "unsupported dtype '" + dt + "' (supported: F32, F64, I64)");
    if (!info.contains("shape") || !info["shape"].is_array()) fail(8, field, "missing array field 'shape'");
    for (const auto& d : info["shape"]) {
      const auto dim = detail::json_unsigned(d);
      if (!dim || *dim > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
        fail(8, field, "shape entries must be non-negative integers");
      e.shape.push_back(static_cast<std::int64_t>(*dim));
    }
    const std::optional<std::uint64_t> count = detail::element_count(e.shape);
    if (!count)
      fail(8, field, "shape " + detail::shape_string(e.shape) + " has more than 2^60 elements (ignoring zero dimensions)");
    if (!info.contains("data_offsets") || !info["data_offsets"].is_array() || info["data_offsets"].size() != 2)
      fail(8, field, "missing field 'data_offsets' (an array [begin, end])");
    const auto b = detail::json_unsigned(info["data_offsets"][0]);
    const auto en = detail::json_unsigned(info["data_offsets"][1]);
    if (!b || !en || *b > *en) fail(8, field, "data_offsets must be non-negative integers with begin <= end");
    e.begin = *b;
    e.end = *en;
    if (e.end > data_size)
      fail(data_start + std::min(e.begin, data_size), field,
           "data_offsets [" + std::to_string(e.begin) + ", " + std::to_string(e.end) + "] exceed the " +
               std::to_string(data_size) + "-byte data buffer (truncated or corrupt file)");
    if (*count * dtype_size(e.dtype) != e.end - e.begin)
      fail(data_start + e.begin, field,
           "shape " + detail::shape_string(e.shape) + " of " + dt + " does not match data_offsets [" +
               std::to_string(e.begin) + ", " + std::to_string(e.end) + "] (" + std::to_string(e.end - e.begin) +
               " bytes)");
    entries.push_back(std::move(e));
  }
  std::sort(entries.begin(), entries.end(),
            [](const Entry& a, const Entry& b) { return a.begin != b.begin ? a.begin < b.begin : a.end < b.end; });
  std::uint64_t expected = 0;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const Entry& e = entries[i];
    if (e.begin < expected)
      fail(data_start + e.begin, "tensor '" + e.name + "'", "data overlaps tensor '" + entries[i - 1].name + "'");
    if (e.begin > expected)
      fail(data_start + expected, "tensor '" + e.name + "'",
           "data buffer has a hole of " + std::to_string(e.begin - expected) + " bytes before this tensor");
    expected = e.end;
  }
  if (expected != data_size)
    fail(data_start + expected, "data buffer",
         std::to_string(data_size - expected) + " bytes after the last tensor belong to no tensor");
  for (Entry& e : entries) {
    std::vector<std::byte> raw(e.end - e.begin);
    if (!raw.empty()) std::memcpy(raw.data(), image.data() + data_start + e.begin, raw.size());
    file.tensors.emplace(e.name, Tensor(e.dtype, std::move(e.shape), std::move(raw)));
  }
  return file;
}
#else
;
#endif

/// Writes `file` to `path` atomically (write_file_atomically). Throws dyngraph::Error on I/O failure.
inline void save_safetensors(const std::filesystem::path& path, const TensorFile& file) {
  write_file_atomically(path, encode_safetensors(file));
}

/// Reads and parses the file at `path` (whole file in memory; regular files only). Throws InputError if it
/// cannot be read or is malformed; TensorFile::source is the path.
inline TensorFile load_safetensors(const std::filesystem::path& path) {
  const std::string image = read_input_file(path);
  return read_guarded(path.string(), [&] { return decode_safetensors(image, path.string()); });
}

}  // namespace dyngraph::io
