#include <doctest/doctest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <new>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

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

TEST_CASE("error messages from pieces read as std::to_string and operator+ would write them") {
  using dyngraph::detail::message;
  const std::string text = "s";
  CHECK(message({"a", 3, " ", -7L, " ", 5u, " ", std::size_t{12}, " ", 2.5, " ", 0.1f, " ", text, std::string_view("v")}) ==
        "a3 -7 5 12 2.500000 0.100000 sv");
  CHECK(message({std::numeric_limits<std::int64_t>::min(), " ", std::numeric_limits<std::uint64_t>::max()}) ==
        "-9223372036854775808 18446744073709551615");
  CHECK(message({-1e-7, " ", 1e20}) == "-0.000000 100000000000000000000.000000");
  CHECK(message({}).empty());
  try {
    dyngraph::detail::throw_message<GraphError>({"relation ", std::string_view("near"), ": "}, {"edge ", 4, " is bad"});
    FAIL("no exception");
  } catch (const GraphError& e) {
    CHECK(std::string(e.what()) == "relation near: edge 4 is bad");
  }
  try {
    dyngraph::detail::throw_input_error("map.osm", InputError::Location::at_line(3), {"way ", 10, " nd"},
                                        {"references node ", 7, ", which does not exist"});
    FAIL("no exception");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()) == "map.osm:3: way 10 nd: references node 7, which does not exist");
    CHECK(e.field() == "way 10 nd");
    CHECK(e.problem() == "references node 7, which does not exist");
  }
}

namespace {
// Tells which overload of the call operator FunctionRef reached.
struct ConstOrNot {
  std::string operator()() { return "non-const"; }
  std::string operator()() const { return "const"; }
};
int twice(int x) { return 2 * x; }
int call_with_three(FunctionRef<int(int)> f) { return f(3); }
}  // namespace

TEST_CASE("FunctionRef calls the referenced callable itself, with its arguments and result forwarded") {
  int calls = 0;
  auto counting = [&calls](int x) mutable { return x + ++calls; };
  CHECK(call_with_three(counting) == 4);
  CHECK(call_with_three(counting) == 5);  // the same object: its state persists across references
  CHECK(calls == 2);
  int offset = 10;
  auto mutable_state = [offset](int x) mutable { return x + offset++; };
  FunctionRef<int(int)> ref(mutable_state);
  CHECK(ref(1) == 11);
  CHECK(ref(1) == 12);
  CHECK(mutable_state(1) == 13);  // no copy was taken
  CHECK(call_with_three([](int x) { return x * x; }) == 9);  // a temporary lives through the call
  int (*pointer)(int) = &twice;
  CHECK(call_with_three(pointer) == 6);

  std::string text = "a";
  FunctionRef<void(std::string&, std::string&&)> append = [](std::string& out, std::string&& more) { out += more; };
  append(text, std::string("bc"));
  CHECK(text == "abc");

  ConstOrNot mutable_object;
  const ConstOrNot const_object;
  CHECK(FunctionRef<std::string()>(mutable_object)() == "non-const");
  CHECK(FunctionRef<std::string()>(const_object)() == "const");

  auto move_only = [owned = std::make_unique<int>(7)](int x) { return x + *owned; };  // std::function refuses it
  CHECK(call_with_three(move_only) == 10);
  FunctionRef<int(int)> copy = ref;  // copying the reference refers to the same callable
  CHECK(copy(0) == 13);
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

TEST_CASE("write_file_atomically removes the partial temporaries of a killed earlier writer, and nothing else") {
  dyngraph::testing::ScratchDir dir("atomic-debris");
  // A writer killed with -9 leaves `.m.bin.tmp-<its pid>-<random>`. Make a real dead pid: a child that exits.
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) ::_exit(0);
  int status = 0;
  REQUIRE(::waitpid(child, &status, 0) == child);
  const std::string dead = std::to_string(child), alive = std::to_string(::getppid());
  const std::vector<std::string> orphans = {".m.bin.tmp-" + dead + "-12345", ".m.bin.tmp-" + dead + "-9"};
  const std::vector<std::string> kept = {
      ".m.bin.tmp-" + alive + "-777",   // a live writer's file
      ".other.bin.tmp-" + dead + "-1",  // another target's
      ".m.bin.tmp-" + dead + "-1x",     // not our pattern
      ".m.bin.tmp" + dead,              // not our pattern
      "m.bin.tmp-" + dead + "-1",       // not hidden: not ours
      "notes.txt"};
  for (const auto& n : orphans) std::ofstream(dir.path() / n) << "partial";
  for (const auto& n : kept) std::ofstream(dir.path() / n) << "keep";
  dyngraph::write_file_atomically(dir.path() / "m.bin", "complete");
  for (const auto& n : orphans) CHECK_MESSAGE(!std::filesystem::exists(dir.path() / n), n);
  for (const auto& n : kept) CHECK_MESSAGE(std::filesystem::exists(dir.path() / n), n);
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path())) ++files;
  CHECK(files == kept.size() + 1);  // and the write itself left no temporary
}

TEST_CASE("read_input_file refuses what is not a regular file, and read_guarded names the file") {
  dyngraph::testing::ScratchDir dir("input-file");
  const auto fifo = dir.path() / "pipe";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  const std::string fifo_error = fifo.string() + ": file: not a regular file (a directory, FIFO, socket or device); expected a file";
  CHECK_THROWS_WITH_AS(dyngraph::read_input_file(fifo), fifo_error.c_str(), dyngraph::InputError);
  CHECK_THROWS_WITH_AS(dyngraph::read_input_file(dir.path() / "none"), doctest::Contains("no such file"), dyngraph::InputError);
  CHECK_THROWS_WITH_AS(dyngraph::read_guarded("f.bin", []() -> int { throw std::bad_alloc(); }),
                       doctest::Contains("f.bin: out of memory while reading"), dyngraph::InputError);
  CHECK_THROWS_WITH_AS(dyngraph::read_guarded("f.bin", []() -> int { return std::stoi("x"); }),
                       doctest::Contains("f.bin: unreadable: stoi"), dyngraph::InputError);
  CHECK_THROWS_WITH_AS(dyngraph::parse_json_input("[1e309]", "n.json"), doctest::Contains("n.json: json: invalid JSON: "),
                       dyngraph::InputError);
  CHECK_THROWS_WITH_AS(dyngraph::parse_json_input(R"({"a": {"b": 1, "b": 2}})", "d.json"),
                       "d.json: json: invalid JSON: key 'b' appears twice in one object", dyngraph::InputError);
  CHECK(dyngraph::parse_json_input(R"({"a": {"b": 1}, "b": [{"b": 2}, {"b": 3}]})", "ok.json")["b"][1]["b"] == 3);
}
