#include <doctest/doctest.h>

#include <cstring>
#include <random>
#include <string>

#include "dyngraph/io.hpp"
#include "test_support.hpp"

using namespace dyngraph;
using io::DType;
using io::Tensor;
using io::TensorFile;

namespace {

std::string le64(std::uint64_t n) {
  std::string s;
  for (int b = 0; b < 8; ++b) s.push_back(static_cast<char>((n >> (8 * b)) & 0xFF));
  return s;
}

// A file image from a header text and a data buffer, with the correct length prefix.
std::string image_of(const std::string& header, const std::string& data) { return le64(header.size()) + header + data; }

std::string f32_bytes(std::initializer_list<float> v) {
  std::string s(v.size() * 4, '\0');
  std::memcpy(s.data(), std::data(v), s.size());
  return s;
}

// The message of the InputError `image` raises (fails the test if it decodes or throws something else).
std::string decode_error(const std::string& image) {
  try {
    io::decode_safetensors(image, "bad.safetensors");
  } catch (const InputError& e) {
    return e.what();
  }
  FAIL("decoding did not throw InputError");
  return {};
}

TensorFile sample_file() {
  TensorFile f;
  RowMatrix<float> w(2, 3);
  w << 1.5f, -2.0f, 0.25f, 4.0f, 5.0f, -6.5f;
  f.tensors["layer.weight"] = Tensor::from_matrix(w);
  const std::vector<double> b{0.125, -1e300};
  f.tensors["layer.bias"] = Tensor::from_values<double>({2}, b);
  const std::vector<std::int64_t> step{42};
  f.tensors["step"] = Tensor::from_values<std::int64_t>({}, step);
  f.tensors["empty"] = Tensor::from_values<float>({0, 4}, std::span<const float>());
  f.metadata["config"] = R"({"lr": 0.001})";
  return f;
}

}  // namespace

TEST_CASE("safetensors: the writer produces the documented byte layout") {
  TensorFile f;
  f.tensors["a"] = Tensor::from_values<float>({2}, std::vector<float>{1.0f, -2.0f});
  const std::string header = R"({"a":{"data_offsets":[0,8],"dtype":"F32","shape":[2]}})";  // 54 bytes
  const std::string padded = header + std::string(2, ' ');                                 // 56 = 7 * 8
  CHECK(io::encode_safetensors(f) == image_of(padded, f32_bytes({1.0f, -2.0f})));
}

TEST_CASE("safetensors: the reader accepts a hand-written file") {
  const std::string header =
      R"({"__metadata__":{"format":"pt"},"y":{"dtype":"F32","shape":[1,2],"data_offsets":[4,12]},)"
      R"("x":{"dtype":"F32","shape":[],"data_offsets":[0,4]}})";
  const TensorFile f = io::decode_safetensors(image_of(header, f32_bytes({3.0f, 7.0f, -8.0f})), "hand");
  CHECK(f.metadata.at("format") == "pt");
  CHECK(f.at("x").shape().empty());
  CHECK(f.at("x").values<float>() == std::vector<float>{3.0f});
  const RowMatrix<float> y = f.matrix<float>("y");
  REQUIRE(y.rows() == 1);
  REQUIRE(y.cols() == 2);
  CHECK(y(0, 0) == 7.0f);
  CHECK(y(0, 1) == -8.0f);
}

TEST_CASE("safetensors: save and load round trip every dtype, scalars, empty tensors and metadata") {
  testing::ScratchDir dir("safetensors");
  const TensorFile f = sample_file();
  io::save_safetensors(dir.path() / "m.safetensors", f);
  const TensorFile g = io::load_safetensors(dir.path() / "m.safetensors");
  CHECK(g.source == (dir.path() / "m.safetensors").string());
  CHECK(g.metadata == f.metadata);
  REQUIRE(g.tensors.size() == f.tensors.size());
  for (const auto& [name, t] : f.tensors) {
    const Tensor& u = g.at(name);
    CHECK(u.dtype() == t.dtype());
    CHECK(u.shape() == t.shape());
    CHECK(std::equal(u.bytes().begin(), u.bytes().end(), t.bytes().begin(), t.bytes().end()));
  }
  CHECK(g.at("layer.bias").values<double>()[1] == -1e300);
  CHECK(g.at("step").values<std::int64_t>() == std::vector<std::int64_t>{42});
  CHECK(g.matrix<float>("empty").rows() == 0);
  // Tensors are aligned to their element size: the 8-byte ones come first.
  const std::string image = io::encode_safetensors(f);
  CHECK(image.size() % 4 == 0);
}

TEST_CASE("safetensors: wrong dtype or missing names are reported with the tensor name") {
  const TensorFile f = [] {
    TensorFile t = sample_file();
    t.source = "m.safetensors";
    return t;
  }();
  CHECK_THROWS_WITH_AS(f.matrix<double>("layer.weight"),
                       "m.safetensors: tensor 'layer.weight': dtype is F32, expected F64", InputError);
  CHECK_THROWS_WITH_AS(f.at("nope"), "m.safetensors: tensor 'nope': not in the file", InputError);
  CHECK_THROWS_WITH_AS(f.meta("epoch"), "m.safetensors: __metadata__ 'epoch': not in the file", InputError);
}

TEST_CASE("safetensors: a corpus of corrupt files gives InputErrors naming the offset and the tensor") {
  const std::string ok = R"({"t":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}})";
  const std::string data = f32_bytes({1.0f, 2.0f});
  struct Case {
    const char* what;
    std::string image;
    std::string message;
  };
  const std::vector<Case> corpus{
      {"empty file", "", "bad.safetensors@byte 0: header length: file has 0 bytes, too short"},
      {"truncated length", std::string("\x10\x00\x00", 3), "file has 3 bytes, too short"},
      {"header longer than file", le64(1000) + ok,
       "@byte 0: header length: header length 1000 exceeds the 54 bytes after the length field"},
      {"huge header length", le64(~0ull) + ok, "header length 18446744073709551615 exceeds"},
      {"not an object", image_of("[1, 2]", ""), "@byte 8: header: expected a JSON object"},
      {"bad JSON", image_of(R"({"t": {"dtype": "F32",)", ""), "@byte 30: header: invalid JSON"},
      {"truncated data", image_of(ok, data.substr(0, 6)),
       "@byte 62: tensor 't': data_offsets [0, 8] exceed the 6-byte data buffer"},
      {"unsupported dtype", image_of(R"({"h":{"dtype":"BF16","shape":[1],"data_offsets":[0,2]}})", "ab"),
       "tensor 'h': unsupported dtype 'BF16' (supported: F32, F64, I64)"},
      {"shape mismatch", image_of(R"({"t":{"dtype":"F32","shape":[3],"data_offsets":[0,8]}})", data),
       "tensor 't': shape [3] of F32 does not match data_offsets [0, 8] (8 bytes)"},
      {"negative dim", image_of(R"({"t":{"dtype":"F32","shape":[-2],"data_offsets":[0,8]}})", data),
       "tensor 't': shape entries must be non-negative integers"},
      {"float dim", image_of(R"({"t":{"dtype":"F32","shape":[2.0],"data_offsets":[0,8]}})", data),
       "shape entries must be non-negative integers"},
      {"overflowing shape",
       image_of(R"({"t":{"dtype":"F64","shape":[4294967296,4294967296],"data_offsets":[0,8]}})", data),
       "@byte 8: tensor 't': shape [4294967296, 4294967296] has more than 2^60 elements"},
      {"overflow hidden behind a zero dimension (to_matrix would multiply 2^62 x 2)",
       image_of(R"({"t":{"dtype":"F64","shape":[0,4611686018427387904,2],"data_offsets":[0,0]}})", ""),
       "@byte 8: tensor 't': shape [0, 4611686018427387904, 2] has more than 2^60 elements"},
      {"duplicate key: the last would win silently",
       image_of(R"({"t":{"dtype":"F64","shape":[1],"data_offsets":[0,8]},"t":{"dtype":"F64","shape":[1],"data_offsets":[0,8]}})", data),
       "bad.safetensors: header: invalid JSON: key 't' appears twice in one object"},
      {"number overflow inside the header", image_of(R"({"t":{"dtype":"F64","shape":[1e309],"data_offsets":[0,8]}})", data),
       "bad.safetensors: header: invalid JSON: "},
      {"reversed offsets", image_of(R"({"t":{"dtype":"F32","shape":[0],"data_offsets":[8,0]}})", data), "begin <= end"},
      {"missing offsets", image_of(R"({"t":{"dtype":"F32","shape":[2]}})", data), "missing field 'data_offsets'"},
      {"unknown key", image_of(R"({"t":{"dtype":"F32","shape":[2],"data_offsets":[0,8],"x":1}})", data),
       "unexpected key 'x'"},
      {"overlap",
       image_of(R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},)"
                R"("b":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})",
                data),
       "data overlaps tensor 'a'"},
      {"hole", image_of(R"({"t":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})", data),
       "tensor 't': data buffer has a hole of 4 bytes"},
      {"trailing bytes", image_of(ok, data + "xyz"), "3 bytes after the last tensor belong to no tensor"},
      {"metadata not strings", image_of(R"({"__metadata__":{"step":3}})", ""),
       "__metadata__ 'step': expected a string value"},
      {"tensor not an object", image_of(R"({"t":7})", ""), "tensor 't': expected an object"},
  };
  for (const Case& c : corpus) {
    const std::string what = c.what;
    CAPTURE(what);
    const std::string msg = decode_error(c.image);
    CHECK_MESSAGE(msg.find(c.message) != std::string::npos, msg);
  }
  // The unsupported dtype is its own error class, so callers can tell "not implemented" from "corrupt".
  CHECK_THROWS_AS(io::decode_safetensors(corpus[7].image, "x"), UnsupportedError);
}

TEST_CASE("safetensors: random byte flips and truncations never crash and only throw InputError") {
  const std::string good = io::encode_safetensors(sample_file());
  std::mt19937_64 rng(7);
  int rejected = 0, accepted = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string img = good;
    const int kind = trial % 3;
    if (kind == 0) {
      img.resize(std::uniform_int_distribution<std::size_t>(0, good.size() - 1)(rng));
    } else {
      const int flips = 1 + static_cast<int>(rng() % 4);
      for (int k = 0; k < flips; ++k) {
        // Bias towards the length field and header, where structure lives.
        const std::size_t limit = (kind == 1) ? std::min<std::size_t>(good.size(), 200) : good.size();
        img[rng() % limit] = static_cast<char>(rng() & 0xFF);
      }
    }
    try {
      const TensorFile f = io::decode_safetensors(img, "fuzz");
      ++accepted;
      for (const auto& [name, t] : f.tensors) {
        std::int64_t n = 1;
        for (auto d : t.shape()) n *= d;
        CHECK(static_cast<std::size_t>(n) * io::dtype_size(t.dtype()) == t.bytes().size());
      }
    } catch (const InputError&) {
      ++rejected;
    }
  }
  CHECK(rejected > 1000);  // every truncation must be rejected
  CHECK(accepted > 0);     // flips inside tensor data are harmless
}
