#pragma once
// A corpus of malformed files for the INTERACTION readers: each is written into a scratch directory and read;
// the reader must throw an InputError naming that file, the expected line and field, with a message fragment.
#include <doctest/doctest.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "dyngraph/util/atomic_file.hpp"
#include "dyngraph/util/error.hpp"
#include "test_support.hpp"

namespace dyngraph::testing {

struct BadFile {
  std::string name;
  std::string text;
  std::uint64_t line;
  std::string field;
  std::string problem;  // a fragment of the message
};

inline void check_bad_files(const std::vector<BadFile>& corpus,
                            const std::function<void(const std::filesystem::path&)>& read) {
  ScratchDir dir("interaction-bad");
  for (const BadFile& bad : corpus) {
    CAPTURE(bad.name);
    const auto path = dir.path() / bad.name;
    write_file_atomically(path, bad.text);
    try {
      read(path);
      FAIL("no error for " << bad.name);
    } catch (const InputError& e) {
      const std::string what = e.what();
      CAPTURE(what);
      CHECK(e.file() == path.string());
      REQUIRE(e.line().has_value());
      CHECK(*e.line() == bad.line);
      CHECK(e.field() == bad.field);
      CHECK(what.find(bad.problem) != std::string::npos);
      CHECK(what.find(path.string() + ":" + std::to_string(bad.line) + ": " + bad.field) == 0);
    }
  }
}

}  // namespace dyngraph::testing
