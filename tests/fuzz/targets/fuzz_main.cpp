// libFuzzer entry shared by every fuzz program: runs the target named by dyngraph_fuzz_target_name (defined by
// target_name.cpp, compiled once per program). Compiled once for all programs (tests/fuzz/extra.cmake), so the
// readers are not compiled ten times. InputError is the reader doing its job; everything else is a finding.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz/fuzz_targets.hpp"

extern const char* const dyngraph_fuzz_target_name;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const dyngraph::fuzzing::FuzzTarget& target = dyngraph::fuzzing::fuzz_target(dyngraph_fuzz_target_name);
  dyngraph::fuzzing::accepts(target, std::string_view(reinterpret_cast<const char*>(data), size));
  return 0;
}
