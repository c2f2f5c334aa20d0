// Copies of 32- and 64-byte constant blocks, the pattern GCC 12.2 miscompiles with AVX-512 enabled: an initializer
// list or constant array whose leading elements repeat one value and whose tail is zero ({3, 3, 0, 0} of int64)
// was stored as a broadcast of that value ({3, 3, 3, 3}), at -O2 and -O3. cmake/dyngraphNativeArch.cmake compiles
// this program with the ISA flags at configure time and adds a work-around flag when it fails; ctest runs it again
// as built with the project's flags (tests/CMakeLists.txt), so a build that would hit the bug fails a test.
// Exit status 0: every copy is right; 1: a copy was wrong, and the program prints which.
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

namespace {

int wrong_copies = 0;
volatile int run_time_three = 3;

// The expected values come from a loop over run-time values, so that they are not formed from a constant block.
template <class T>
void check(const char* what, const T* got, int n, int leading) {
  const T value = static_cast<T>(run_time_three);
  for (int i = 0; i < n; ++i) {
    const T want = i < leading ? value : T(0);
    if (got[i] != want) {
      std::printf("wrong copy of a constant block: %s, element %d\n", what, i);
      ++wrong_copies;
      return;
    }
  }
}

__attribute__((noinline)) std::vector<std::int64_t> int64_list_2_of_4() { return {3, 3, 0, 0}; }
__attribute__((noinline)) std::vector<std::int64_t> int64_list_3_of_4() { return {3, 3, 3, 0}; }
__attribute__((noinline)) std::vector<double> double_list_2_of_4() { return {3.0, 3.0, 0.0, 0.0}; }
__attribute__((noinline)) std::vector<std::int64_t> int64_list_4_of_8() { return {3, 3, 3, 3, 0, 0, 0, 0}; }
__attribute__((noinline)) std::vector<float> float_list_4_of_8() { return {3, 3, 3, 3, 0, 0, 0, 0}; }
__attribute__((noinline)) std::vector<std::int32_t> int32_list_8_of_16() {
  return {3, 3, 3, 3, 3, 3, 3, 3, 0, 0, 0, 0, 0, 0, 0, 0};
}
__attribute__((noinline)) void int64_array_copy(std::int64_t* out) {
  const std::int64_t block[4] = {3, 3, 0, 0};
  std::memcpy(out, block, sizeof block);
}
__attribute__((noinline)) void double_array_copy(double* out) {
  const double block[8] = {3, 3, 3, 3, 3, 3, 0, 0};
  std::memcpy(out, block, sizeof block);
}

}  // namespace

int main() {
  check("std::vector<int64_t>{3, 3, 0, 0}", int64_list_2_of_4().data(), 4, 2);
  check("std::vector<int64_t>{3, 3, 3, 0}", int64_list_3_of_4().data(), 4, 3);
  check("std::vector<double>{3, 3, 0, 0}", double_list_2_of_4().data(), 4, 2);
  check("std::vector<int64_t>{3 x 4, 0 x 4}", int64_list_4_of_8().data(), 8, 4);
  check("std::vector<float>{3 x 4, 0 x 4}", float_list_4_of_8().data(), 8, 4);
  check("std::vector<int32_t>{3 x 8, 0 x 8}", int32_list_8_of_16().data(), 16, 8);
  std::int64_t int64_block[4];
  int64_array_copy(int64_block);
  check("memcpy of const int64_t[4]{3, 3, 0, 0}", int64_block, 4, 2);
  double double_block[8];
  double_array_copy(double_block);
  check("memcpy of const double[8]{3 x 6, 0 x 2}", double_block, 8, 6);
  return wrong_copies == 0 ? 0 : 1;
}
