#pragma once
/// \file
/// Error types thrown by dyngraph. Every reader reports bad input as an InputError that names the file,
/// the position (line, or byte offset for binary files), the field, and what was expected.

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "dyngraph/util/compiled_functions.hpp"

namespace dyngraph {

/// Base class of every exception dyngraph throws on purpose.
class Error : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// A structural error in a graph (dangling edge, out-of-range index, mismatched sizes).
class GraphError : public Error {
public:
  using Error::Error;
};

/// Malformed input data. what() reads "FILE:LINE: FIELD: PROBLEM" (or "FILE@byte OFFSET: ...").
class InputError : public Error {
public:
  /// Where in the input the problem is. A text line (1-based) or a byte offset (0-based), or neither.
  struct Location {
    std::optional<std::uint64_t> line;
    std::optional<std::uint64_t> byte_offset;
    static Location at_line(std::uint64_t l) { return {l, std::nullopt}; }
    static Location at_byte(std::uint64_t b) { return {std::nullopt, b}; }
    static Location none() { return {}; }
  };

  InputError(std::string file, Location where, std::string field, std::string problem)
      : Error(format(file, where, field, problem)),
        file_(std::move(file)),
        where_(where),
        field_(std::move(field)),
        problem_(std::move(problem)) {}

  const std::string& file() const noexcept { return file_; }
  std::optional<std::uint64_t> line() const noexcept { return where_.line; }
  std::optional<std::uint64_t> byte_offset() const noexcept { return where_.byte_offset; }
  const std::string& field() const noexcept { return field_; }
  const std::string& problem() const noexcept { return problem_; }

private:
  // Defined after the class: compiled once with dyngraph::compiled (see compiled_functions.hpp), not in every
  // translation unit that throws an InputError.
  static std::string format(const std::string& file, Location where, const std::string& field,
                            const std::string& problem);

  std::string file_;
  Location where_;
  std::string field_;
  std::string problem_;
};

#if DYNGRAPH_FUNCTION_BODIES
DYNGRAPH_DECL std::string InputError::format(const std::string& file, Location where, const std::string& field,
                                             const std::string& problem) {
  std::string s = file.empty() ? std::string("<input>") : file;
  if (where.line) s += ":" + std::to_string(*where.line);
  if (where.byte_offset) s += "@byte " + std::to_string(*where.byte_offset);
  s += ": ";
  if (!field.empty()) s += field + ": ";
  s += problem;
  return s;
}
#endif

/// An input feature this library recognises but does not implement (e.g. a parquet codec).
class UnsupportedError : public InputError {
public:
  using InputError::InputError;
};

}  // namespace dyngraph
