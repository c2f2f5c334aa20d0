// Partner of check_safetensors.py: `write PATH` writes the tensors the Python side expects; `check PATH` reads
// the file the Python side wrote and exits non-zero (printing why) if any name, shape, dtype or value differs.
// Both sides compute the values from the same closed-form rules (exact in binary floating point).
#include <cstdint>
#include <iostream>
#include <string>
#include <vector>

#include "dyngraph/io.hpp"

using namespace dyngraph;

namespace {

int fail(const std::string& why) {
  std::cerr << "safetensors_tool: " << why << "\n";
  return 1;
}

template <class T>
bool same(const io::Tensor& t, const std::vector<std::int64_t>& shape, const std::vector<T>& want) {
  return t.dtype() == io::dtype_of<T>() && t.shape() == shape && t.values<T>() == want;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) return fail("usage: safetensors_tool write|check PATH");
  const std::string mode = argv[1];
  try {
    if (mode == "write") {
      io::TensorFile f;
      std::vector<float> w(12);
      for (int i = 0; i < 12; ++i) w[i] = static_cast<float>(i) * 0.5f - 2.0f;
      f.tensors["w"] = io::Tensor::from_values<float>({3, 4}, w);
      std::vector<double> d(5);
      for (int i = 0; i < 5; ++i) d[i] = 1.0 / (i + 1);
      f.tensors["d"] = io::Tensor::from_values<double>({5}, d);
      std::vector<std::int64_t> n(4);
      for (int i = 0; i < 4; ++i) n[i] = (i - 2) * 1'000'000'000'000LL;
      f.tensors["n"] = io::Tensor::from_values<std::int64_t>({2, 2}, n);
      f.tensors["s"] = io::Tensor::from_values<float>({}, std::vector<float>{3.25f});
      f.metadata = {{"epoch", "3"}, {"note", "from c++"}};
      io::save_safetensors(argv[2], f);
      return 0;
    }
    if (mode == "check") {
      const io::TensorFile f = io::load_safetensors(argv[2]);
      if (f.tensors.size() != 3) return fail("expected 3 tensors");
      std::vector<float> a(6);
      for (int i = 0; i < 6; ++i) a[i] = static_cast<float>(i) * -0.75f;
      if (!same<float>(f.at("a"), {2, 3}, a)) return fail("tensor 'a' differs");
      std::vector<double> b(4);
      for (int i = 0; i < 4; ++i) b[i] = i * 0.125;
      if (!same<double>(f.at("b"), {4}, b)) return fail("tensor 'b' differs");
      if (!same<std::int64_t>(f.at("c"), {3}, {-5, 0, 1LL << 40})) return fail("tensor 'c' differs");
      if (f.metadata != std::map<std::string, std::string>{{"format", "pt"}, {"who", "python"}})
        return fail("metadata differs");
      return 0;
    }
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  return fail("unknown mode " + mode);
}
