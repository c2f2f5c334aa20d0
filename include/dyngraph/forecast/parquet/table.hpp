#pragma once
/// \file
/// A flat column table, what the parquet reader returns and the writer takes. Each column holds one entry
/// per row in `valid` (1 = value present) and in its value vector (null rows hold a default: false, 0, NaN
/// or ""). Physical types map to value vectors: BOOLEAN -> bool; INT32, INT64 -> int64; FLOAT, DOUBLE ->
/// double; BYTE_ARRAY, FIXED_LEN_BYTE_ARRAY -> string (raw bytes). Value types; not synchronised.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "dyngraph/forecast/parquet/metadata.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph::forecast::parquet {

using ColumnValues =
    std::variant<std::vector<bool>, std::vector<std::int64_t>, std::vector<double>, std::vector<std::string>>;

/// The value vector alternative that holds a physical type (index into ColumnValues).
DYNGRAPH_DECL std::size_t value_kind(PhysicalType t)
#if DYNGRAPH_FUNCTION_BODIES
{
  switch (t) {
    case PhysicalType::Boolean: return 0;
    case PhysicalType::Int32:
    case PhysicalType::Int64: return 1;
    case PhysicalType::Float:
    case PhysicalType::Double: return 2;
    default: return 3;
  }
}
#else
;
#endif

struct Column {
  std::string name;
  PhysicalType type = PhysicalType::Int64;
  Repetition repetition = Repetition::Optional;  ///< Required or Optional (flat tables only)
  std::optional<std::int32_t> converted_type;    ///< parquet ConvertedType (converted::utf8, ...), if any
  std::int32_t type_length = 0;                  ///< bytes per value of a FIXED_LEN_BYTE_ARRAY column
  std::vector<std::uint8_t> valid;               ///< one per row
  ColumnValues values;                           ///< one per row, the alternative given by value_kind(type)

  Index size() const { return static_cast<Index>(valid.size()); }
  bool is_null(Index row) const { return valid[static_cast<std::size_t>(row)] == 0; }
  Index null_count() const {
    Index n = 0;
    for (std::uint8_t v : valid) n += v == 0;
    return n;
  }
};

/// Builds a column; an empty `valid` makes it REQUIRED (all rows present), otherwise OPTIONAL.
/// `values` must be the alternative value_kind(type) with valid.size() entries (or any size if valid is empty).
DYNGRAPH_DECL Column make_column(std::string name, PhysicalType type, ColumnValues values, std::vector<std::uint8_t> valid = {})
#if DYNGRAPH_FUNCTION_BODIES
{
  Column c;
  c.name = std::move(name);
  c.type = type;
  c.values = std::move(values);
  const std::size_t n = std::visit([](const auto& v) { return v.size(); }, c.values);
  if (c.values.index() != value_kind(type)) throw Error("make_column '" + c.name + "': values do not match " + to_string(type));
  if (valid.empty()) {
    c.repetition = Repetition::Required;
    c.valid.assign(n, 1);
  } else {
    if (valid.size() != n) throw Error("make_column '" + c.name + "': valid and values differ in length");
    c.repetition = Repetition::Optional;
    c.valid = std::move(valid);
  }
  if (type == PhysicalType::ByteArray) c.converted_type = converted::utf8;
  return c;
}
#else
;
#endif

/// Columns of equal length, with the name of the source (file) for error messages.
struct Table {
  std::string source;
  Index num_rows = 0;
  std::vector<Column> columns;

  const Column* find(std::string_view name) const {
    for (const Column& c : columns)
      if (c.name == name) return &c;
    return nullptr;
  }
  /// The named column; throws InputError(source, "column 'NAME'", "missing") if absent.
  const Column& column(std::string_view name) const {
    if (const Column* c = find(name)) return *c;
    throw InputError(source, InputError::Location::none(), "column '" + std::string(name) + "'",
                     "missing from the table");
  }
  /// Typed views of a named column; throw InputError naming the column and the expected type.
  const std::vector<std::int64_t>& int64s(std::string_view name) const { return typed<std::int64_t>(name, "an integer"); }
  const std::vector<double>& doubles(std::string_view name) const { return typed<double>(name, "a FLOAT/DOUBLE"); }
  const std::vector<std::string>& strings(std::string_view name) const { return typed<std::string>(name, "a BYTE_ARRAY"); }
  const std::vector<bool>& bools(std::string_view name) const { return typed<bool>(name, "a BOOLEAN"); }

private:
  template <class T>
  const std::vector<T>& typed(std::string_view name, const char* expected) const {
    const Column& c = column(name);
    if (const auto* v = std::get_if<std::vector<T>>(&c.values)) return *v;
    throw InputError(source, InputError::Location::none(), "column '" + std::string(name) + "'",
                     std::string("expected ") + expected + " column, got " + to_string(c.type));
  }
};

}  // namespace dyngraph::forecast::parquet
