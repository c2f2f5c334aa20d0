// usage: fuzz_write_seeds DIR
// Writes the seed corpus of every fuzz target into DIR/<target>/ (./dev fuzz builds it before fuzzing, so no
// corpus is committed).
#include <exception>
#include <filesystem>
#include <iostream>
#include <string>

#include "fuzz/fuzz_seeds.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_write_seeds DIR\n";
    return 2;
  }
  try {
    for (const dyngraph::fuzzing::FuzzTarget& target : dyngraph::fuzzing::fuzz_targets())
      dyngraph::fuzzing::write_seeds(target, std::filesystem::path(argv[1]) / std::string(target.name));
  } catch (const std::exception& e) {
    std::cerr << "fuzz_write_seeds: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
