#pragma once
/// \file
/// The boundary every reader goes through: reading a whole input file (regular files only, so a FIFO or a
/// device cannot block or stream forever) and turning any failure of a parser that is not a dyngraph::Error
/// (std::bad_alloc, std::out_of_range from a library, ...) into an InputError naming the file.

#include <exception>
#include <filesystem>
#include <fstream>
#include <new>
#include <string>
#include <system_error>
#include <utility>

#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph {

namespace detail {
/// read_guarded's handler, called from its catch block: rethrows the exception in flight as read_guarded says.
/// One cold function instead of the handlers' code in every read_guarded instantiation.
[[noreturn, gnu::cold, gnu::noinline]] inline void rethrow_as_input_error(const std::string& file) {
  try {
    throw;
  } catch (const Error&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw InputError(file, InputError::Location::none(), "",
                     "out of memory while reading (a size in the file is larger than the memory available)");
  } catch (const std::exception& e) {
    throw InputError(file, InputError::Location::none(), "", std::string("unreadable: ") + e.what());
  }
}
}  // namespace detail

/// Runs `read()` and returns its result. dyngraph::Error passes unchanged; std::bad_alloc and any other
/// std::exception become an InputError for `file` (no position: the failing parser did not know it) whose
/// problem names what happened. Use it at each public reader entry point, so no bare library message escapes.
template <class Read>
auto read_guarded(const std::string& file, Read&& read) -> decltype(std::forward<Read>(read)()) {
  try {
    return std::forward<Read>(read)();
  } catch (...) {
    detail::rethrow_as_input_error(file);
  }
}

/// The whole content of `path`. Refuses (InputError, field "file") anything that is not a regular file after
/// following symlinks: a directory, FIFO, socket or device. Throws InputError if it cannot be opened or read.
DYNGRAPH_DECL std::string read_input_file(const std::filesystem::path& path)
#if DYNGRAPH_FUNCTION_BODIES
{
  const std::string name = path.string();
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st))
    throw InputError(name, InputError::Location::none(), "file", "cannot open for reading: no such file");
  if (!std::filesystem::is_regular_file(st))
    throw InputError(name, InputError::Location::none(), "file",
                     "not a regular file (a directory, FIFO, socket or device); expected a file");
  return read_guarded(name, [&] {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(name, InputError::Location::none(), "file", "cannot open for reading");
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) throw InputError(name, InputError::Location::none(), "file", "read error");
    return bytes;
  });
}
#else
;
#endif

}  // namespace dyngraph
