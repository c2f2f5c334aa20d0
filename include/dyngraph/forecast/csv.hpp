#pragma once
/// \file
/// A strict CSV tokenizer (RFC 4180) over an in-memory buffer, header lookup by column name, strict number
/// parsing and the matching writer primitives. Shared by every CSV format of dyngraph::forecast.
///
/// Strict means: every record has exactly as many fields as the header; a quoted field must be followed by a
/// comma or a line end; an unterminated quote, a stray quote inside an unquoted field or an empty line (other
/// than the final line end) is an InputError naming the file and line. Line ends may be LF or CRLF; a leading
/// UTF-8 byte-order mark is skipped.

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "dyngraph/forecast/state_limits.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/input_file.hpp"

namespace dyngraph::forecast {

/// Reads a whole file into memory (read_input_file: regular files only). Throws InputError naming the path if
/// it is not a regular file or cannot be opened or read.
inline std::string read_text_file(const std::filesystem::path& path) { return read_input_file(path); }

/// Record-by-record reader. The first record is the header. Fields are views into the buffer (or, for quoted
/// fields with doubled quotes, into per-record scratch storage): they stay valid until the next call of
/// next_record(). The buffer must outlive the reader. Not thread-safe; one reader per thread.
class CsvReader {
public:
  /// `text`: the whole file; `file`: its name for error messages. Reads the header; throws InputError if the
  /// input is empty, the header is malformed or names a column twice.
  CsvReader(std::string_view text, std::string file) : text_(text), file_(std::move(file)) {
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = 3;
    if (!next_record())
      dyngraph::detail::throw_input_error(file_, InputError::Location::at_line(1), {"header"},
                                          {"empty file, expected a CSV header"});
    for (const std::string_view name : fields_) {
      if (find_column(name))
        dyngraph::detail::throw_input_error(file_, InputError::Location::at_line(1), {"header"},
                                            {"column '", name, "' appears twice"});
      header_names_.emplace_back(name);
    }
    num_columns_ = header_names_.size();
  }

  const std::string& file() const noexcept { return file_; }
  const std::vector<std::string>& header() const noexcept { return header_names_; }

  /// Position of the named column, or nullopt. A linear search: headers have a few dozen columns at most, and
  /// the readers look each one up once, so a hash map here only added code to every file that reads a CSV.
  std::optional<std::size_t> find_column(std::string_view name) const {
    const auto it = std::find(header_names_.begin(), header_names_.end(), name);
    if (it == header_names_.end()) return std::nullopt;
    return static_cast<std::size_t>(it - header_names_.begin());
  }
  /// Position of the named column; throws InputError (line 1, field = name) listing the header if it is missing.
  std::size_t require_column(std::string_view name) const {
    if (auto i = find_column(name)) return *i;
    throw_missing_column(name);
  }

  /// Reads the next record into fields(). Returns false at the end of the input. After the header, throws
  /// InputError if the record's field count differs from the header's.
  bool next_record() {
    fields_.clear();
    scratch_.clear();
    if (pos_ >= text_.size()) return false;
    record_line_ = line_;
    if (text_[pos_] == '\n' || text_[pos_] == '\r') {
      // An empty line is only allowed as the final line end.
      std::size_t p = pos_ + (text_[pos_] == '\r' ? 1 : 0);
      if (p < text_.size() && text_[p] == '\n') ++p;
      if (p >= text_.size() && num_columns_ > 0) {
        pos_ = text_.size();
        return false;
      }
      throw_here({"empty line, expected ", std::max<std::size_t>(num_columns_, 1), " fields"});
    }
    for (;;) {
      std::string_view field;
      if (pos_ < text_.size() && text_[pos_] == '"') {
        field = quoted_field();
      } else {
        const std::size_t start = pos_;
        while (pos_ < text_.size()) {
          const char c = text_[pos_];
          if (c == ',' || c == '\n' || c == '\r') break;
          if (c == '"') throw_here({"field ", fields_.size() + 1, ": quote inside an unquoted field"});
          ++pos_;
        }
        field = text_.substr(start, pos_ - start);
      }
      fields_.push_back(field);
      if (pos_ >= text_.size()) break;
      const char c = text_[pos_];
      if (c == ',') {
        ++pos_;
        continue;
      }
      if (c == '\r') {
        ++pos_;
        if (pos_ >= text_.size() || text_[pos_] != '\n') throw_here({"carriage return without line feed"});
      }
      ++pos_;  // the '\n'
      ++line_;
      break;
    }
    if (num_columns_ > 0 && fields_.size() != num_columns_)
      throw_here({"expected ", num_columns_, " fields as in the header, found ", fields_.size()});
    return true;
  }

  /// Fields of the current record (size == header().size()).
  const std::vector<std::string_view>& fields() const noexcept { return fields_; }
  std::string_view field(std::size_t column) const { return fields_[column]; }
  /// 1-based line on which the current record starts.
  std::uint64_t line() const noexcept { return record_line_; }

  /// An InputError at the current record for the named column.
  InputError error(std::size_t column, std::string problem) const {
    return InputError(file_, InputError::Location::at_line(record_line_), header_names_[column], std::move(problem));
  }
  /// Throws error(column, problem) with the problem given as pieces (see dyngraph/util/error_message.hpp), so
  /// that a check only stores them and the message is built out of the parsing code.
  [[noreturn, gnu::cold, gnu::noinline]] void throw_error(
      std::size_t column, std::initializer_list<dyngraph::detail::MessagePiece> problem) const {
    throw error(column, dyngraph::detail::message(problem));
  }

private:
  InputError error_here(std::string problem) const {
    return InputError(file_, InputError::Location::at_line(record_line_), "record", std::move(problem));
  }
  [[noreturn, gnu::cold, gnu::noinline]] void throw_here(
      std::initializer_list<dyngraph::detail::MessagePiece> problem) const {
    throw error_here(dyngraph::detail::message(problem));
  }
  [[noreturn, gnu::cold, gnu::noinline]] void throw_missing_column(std::string_view name) const {
    std::string have;
    for (const auto& h : header_names_) have += (have.empty() ? "" : ",") + h;
    throw InputError(file_, InputError::Location::at_line(1), std::string(name),
                     "missing column; the header has: " + have);
  }

  std::string_view quoted_field() {
    ++pos_;  // opening quote
    const std::size_t start = pos_;
    bool escaped = false;
    for (;;) {
      if (pos_ >= text_.size()) throw_here({"field ", fields_.size() + 1, ": unterminated quoted field"});
      const char c = text_[pos_];
      if (c == '"') {
        if (pos_ + 1 < text_.size() && text_[pos_ + 1] == '"') {
          escaped = true;
          pos_ += 2;
          continue;
        }
        break;
      }
      if (c == '\n') ++line_;
      ++pos_;
    }
    std::string_view raw = text_.substr(start, pos_ - start);
    ++pos_;  // closing quote
    if (pos_ < text_.size() && text_[pos_] != ',' && text_[pos_] != '\n' && text_[pos_] != '\r')
      throw_here({"field ", fields_.size() + 1, ": text after a closing quote"});
    if (!escaped) return raw;
    std::string& unescaped = scratch_.emplace_back();
    unescaped.reserve(raw.size());
    for (std::size_t i = 0; i < raw.size(); ++i) {
      unescaped.push_back(raw[i]);
      if (raw[i] == '"') ++i;  // skip the second quote of a pair
    }
    return unescaped;
  }

  std::string_view text_;
  std::string file_;
  std::size_t pos_ = 0;
  std::uint64_t line_ = 1, record_line_ = 1;
  std::size_t num_columns_ = 0;
  std::vector<std::string_view> fields_;
  std::vector<std::string> header_names_;
  std::deque<std::string> scratch_;  ///< unescaped quoted fields of the current record (stable addresses)
};

/// Parses a finite decimal number (std::from_chars syntax: no leading '+', no spaces). Throws InputError at the
/// reader's current record and column if the field is empty, not a number, has trailing characters or is
/// NaN/infinite.
DYNGRAPH_DECL double parse_csv_double(const CsvReader& r, std::size_t column)
#if DYNGRAPH_FUNCTION_BODIES
{
  const std::string_view s = r.field(column);
  if (s.empty()) r.throw_error(column, {"empty, expected a number"});
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size()) r.throw_error(column, {"'", s, "' is not a number"});
  if (!std::isfinite(v)) r.throw_error(column, {"'", s, "' is not finite, expected a finite number"});
  return v;
}
#else
;
#endif

/// parse_csv_double for an agent-state column: InputError at the current record and column unless the value
/// passes state_value_problem(quantity) (state_limits.hpp).
inline double parse_csv_state_value(const CsvReader& r, std::size_t column, StateQuantity quantity) {
  const double v = parse_csv_double(r, column);
  if (auto problem = state_value_problem(quantity, v)) r.throw_error(column, {*problem});
  return v;
}

/// Parses an integer. Accepts an integral decimal written with a fractional part of zeros ("7.0", as pandas
/// writes integer columns that held NaN). Throws InputError at the current record and column otherwise.
DYNGRAPH_DECL std::int64_t parse_csv_int(const CsvReader& r, std::size_t column)
#if DYNGRAPH_FUNCTION_BODIES
{
  std::string_view s = r.field(column);
  if (s.empty()) r.throw_error(column, {"empty, expected an integer"});
  if (const auto dot = s.find('.'); dot != std::string_view::npos) {
    const std::string_view frac = s.substr(dot + 1);
    if (frac.empty() || frac.find_first_not_of('0') != std::string_view::npos)
      r.throw_error(column, {"'", s, "' is not an integer"});
    s = s.substr(0, dot);
  }
  std::int64_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || s.empty())
    r.throw_error(column, {"'", r.field(column), "' is not an integer"});
  return v;
}
#else
;
#endif

/// Appends `value` as one CSV field, quoted (with doubled quotes) only if it holds a comma, quote or line end.
DYNGRAPH_DECL void append_csv_field(std::string& out, std::string_view value)
#if DYNGRAPH_FUNCTION_BODIES
{
  if (value.find_first_of(",\"\r\n") == std::string_view::npos) {
    out += value;
    return;
  }
  out += '"';
  for (char c : value) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
}
#else
;
#endif

/// Appends the shortest decimal that parses back to exactly `v` (std::to_chars); NaN appends nothing (an empty
/// field). Infinite values are not representable in the formats and throw dyngraph::Error.
inline void append_csv_double(std::string& out, double v) {
  if (std::isnan(v)) return;
  if (!std::isfinite(v)) throw Error("CSV writer: cannot write an infinite value");
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

/// Appends an integer in decimal.
inline void append_csv_int(std::string& out, std::int64_t v) {
  char buf[24];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

}  // namespace dyngraph::forecast
