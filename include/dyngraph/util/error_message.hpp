#pragma once
/// \file
/// Error messages built out of the checks' code. A check written as
///
///     if (bad) throw GraphError("relation " + name + ": edge " + std::to_string(e) + " is out of range");
///
/// expands every std::string concatenation and std::to_string at the check, in every inline function that checks
/// something, and all of it is optimised in every translation unit that calls the function. Written as
///
///     if (bad) detail::throw_message<GraphError>({"relation ", name, ": edge ", e, " is out of range"});
///
/// the check only stores a few pointers and numbers; the message is built by one small non-template cold function
/// (compiled once per translation unit, whatever the number of checks). The text is the same: a number is written
/// as std::to_string writes it.
///
/// The pieces refer to their arguments (a MessagePiece holds a std::string_view of text), so they live only for
/// the full expression that throws. Not thread-affine; no shared state.

#include <concepts>
#include <initializer_list>
#include <string>
#include <string_view>

#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph::detail {

/// One piece of an error message: text, or a number written as std::to_string writes it (integers in decimal,
/// floating-point numbers as "%f").
class MessagePiece {
public:
  MessagePiece(std::string_view text) noexcept : kind_(Kind::text), text_(text) {}  // NOLINT: implicit by design
  MessagePiece(const char* text) noexcept : kind_(Kind::text), text_(text) {}       // NOLINT
  MessagePiece(const std::string& text) noexcept : kind_(Kind::text), text_(text) {}  // NOLINT
  template <std::signed_integral T>
    requires(!std::same_as<T, char> && !std::same_as<T, signed char>)
  MessagePiece(T value) noexcept : kind_(Kind::signed_integer), signed_(value) {}  // NOLINT
  template <std::unsigned_integral T>
    requires(!std::same_as<T, bool> && !std::same_as<T, char> && !std::same_as<T, unsigned char>)
  MessagePiece(T value) noexcept : kind_(Kind::unsigned_integer), unsigned_(value) {}  // NOLINT
  MessagePiece(double value) noexcept : kind_(Kind::real), real_(value) {}  // NOLINT
  // A char would print as its code with std::to_string but as a character with operator+: say which.
  MessagePiece(char) = delete;
  MessagePiece(bool) = delete;

  void append_to(std::string& out) const;  // compiled once with dyngraph::compiled (see compiled_functions.hpp)

private:
  enum class Kind { text, signed_integer, unsigned_integer, real };
  Kind kind_;
  union {
    std::string_view text_;
    long long signed_;
    unsigned long long unsigned_;
    double real_;
  };
};

#if DYNGRAPH_FUNCTION_BODIES
DYNGRAPH_DECL void MessagePiece::append_to(std::string& out) const {
  switch (kind_) {
    case Kind::text: out += text_; break;
    case Kind::signed_integer: out += std::to_string(signed_); break;
    case Kind::unsigned_integer: out += std::to_string(unsigned_); break;
    case Kind::real: out += std::to_string(real_); break;
  }
}
#endif

/// The pieces joined.
[[gnu::cold, gnu::noinline]] inline std::string message(std::initializer_list<MessagePiece> pieces) {
  std::string out;
  for (const MessagePiece& piece : pieces) piece.append_to(out);
  return out;
}

/// Throws E(message(pieces)); E is an exception type constructible from a std::string.
template <class E>
[[noreturn, gnu::cold, gnu::noinline]] void throw_message(std::initializer_list<MessagePiece> pieces) {
  throw E(message(pieces));
}

/// Throws E(message(prefix) + message(pieces)): for a function whose checks share a prefix (e.g. what is checked).
template <class E>
[[noreturn, gnu::cold, gnu::noinline]] void throw_message(std::initializer_list<MessagePiece> prefix,
                                                          std::initializer_list<MessagePiece> pieces) {
  throw E(message(prefix) + message(pieces));
}

/// Throws InputError(file, where, message(field), message(problem)).
[[noreturn, gnu::cold, gnu::noinline]] inline void throw_input_error(const std::string& file,
                                                                     InputError::Location where,
                                                                     std::initializer_list<MessagePiece> field,
                                                                     std::initializer_list<MessagePiece> problem) {
  throw InputError(file, where, message(field), message(problem));
}

}  // namespace dyngraph::detail
