// Uses an installed dyngraph through find_package(dyngraph) and prints "consumer ok" on success.
#include <iostream>

#include <dyngraph/dyngraph.hpp>

int main() {
  const dyngraph::InputError e("x.csv", dyngraph::InputError::Location::at_line(2), "column 'y'", "expected a number");
  if (e.line() != 2u) return 1;
  std::cout << "consumer ok\n";
}
