#include <doctest/doctest.h>

#include <fstream>
#include <sstream>

#include "dyngraph/util.hpp"
#include "test_support.hpp"

using namespace dyngraph;

TEST_CASE("InputError names file, line and field") {
  const InputError e("tracks.csv", InputError::Location::at_line(17), "column 'x'", "expected a finite number, got 'nan'");
  CHECK(std::string(e.what()) == "tracks.csv:17: column 'x': expected a finite number, got 'nan'");
  CHECK(e.line() == 17u);
  CHECK_FALSE(e.byte_offset().has_value());
  const InputError b("a.parquet", InputError::Location::at_byte(4), "", "wrong magic number");
  CHECK(std::string(b.what()) == "a.parquet@byte 4: wrong magic number");
}

TEST_CASE("write_file_atomically replaces the file and leaves no temporary behind") {
  testing::ScratchDir dir("atomic");
  const auto target = dir.path() / "sub" / "out.txt";
  write_file_atomically(target, "first");
  write_file_atomically(target, "second version");
  std::ifstream in(target);
  std::stringstream ss;
  ss << in.rdbuf();
  CHECK(ss.str() == "second version");
  int entries = 0;
  for ([[maybe_unused]] auto& e : std::filesystem::directory_iterator(target.parent_path())) ++entries;
  CHECK(entries == 1);
}

TEST_CASE("write_file_atomically reports an unwritable target and keeps the old contents") {
  testing::ScratchDir dir("atomic-fail");
  const auto target = dir.path() / "keep.txt";
  write_file_atomically(target, "old");
  // A directory in the way of the rename: the write must fail and the old file must stay intact.
  const auto blocked = dir.path() / "blocked";
  std::filesystem::create_directories(blocked / "inner");
  CHECK_THROWS_AS(write_file_atomically(blocked, "x"), Error);
  std::ifstream in(target);
  std::string s;
  in >> s;
  CHECK(s == "old");
}
