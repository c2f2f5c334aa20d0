// The fuzz targets, replayed: every seed a target is fuzzed from must parse (else fuzzing starts from inputs the
// reader refuses and explores little), and every saved crasher (fuzz/regressions/<target>/) must now parse or
// be refused with InputError, never crash or throw anything else.
#include <doctest/doctest.h>

#include <filesystem>
#include <string>

#include "dyngraph/forecast/csv.hpp"
#include "fuzz/fuzz_seeds.hpp"
#include "test_support.hpp"

using dyngraph::fuzzing::accepts;
using dyngraph::fuzzing::FuzzTarget;
namespace fs = std::filesystem;

TEST_CASE("fuzz seeds: every target parses every seed it is fuzzed from") {
  for (const FuzzTarget& target : dyngraph::fuzzing::fuzz_targets()) {
    CAPTURE(target.name);
    dyngraph::testing::ScratchDir dir("fuzz-seeds");
    dyngraph::fuzzing::write_seeds(target, dir.path());
    int seeds = 0;
    for (const fs::directory_entry& e : fs::directory_iterator(dir.path())) {
      CAPTURE(e.path().filename().string());
      CHECK(accepts(target, dyngraph::forecast::read_text_file(e.path())));
      ++seeds;
    }
    CHECK(seeds > 0);
  }
}

TEST_CASE("fuzz regressions: every saved crasher is parsed or refused with InputError") {
  const fs::path root = dyngraph::testing::test_source_dir() / "fuzz" / "regressions";
  for (const fs::directory_entry& folder : fs::directory_iterator(root)) {
    if (!folder.is_directory()) continue;
    const std::string name = folder.path().filename().string();
    CAPTURE(name);
    const FuzzTarget& target = dyngraph::fuzzing::fuzz_target(name);  // a folder must name a target
    for (const fs::directory_entry& e : fs::directory_iterator(folder.path())) {
      CAPTURE(e.path().filename().string());
      CHECK_NOTHROW(accepts(target, dyngraph::forecast::read_text_file(e.path())));
    }
  }
}
