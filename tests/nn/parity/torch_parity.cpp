// Compares dyngraph::nn layers with PyTorch: the file written by tests/nn/torch_oracle.py holds torch's
// weights, inputs, outputs, a random cotangent and the resulting gradients. Our layers load the weights by
// name, run in float32, and must match outputs, input gradients and parameter gradients within 1e-5
// relative: max |ours - torch| <= 1e-5 * max(|torch|) over each tensor.
#include <doctest/doctest.h>

#include <functional>
#include <map>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "dyngraph/io/safetensors.hpp"
#include "dyngraph/nn.hpp"

using namespace dyngraph;
using namespace dyngraph::nn;
using F = RowMatrix<float>;

namespace {

const io::TensorFile& oracle() {
  static const io::TensorFile file = io::load_safetensors(DYNGRAPH_TORCH_ORACLE_FILE);
  return file;
}

// A torch tensor as our matrix: 1-D vectors (biases, LayerNorm weights) are 1 x n rows here, torch's
// Conv1d weight out x in x 1 is out x in.
F torch_matrix(const std::string& name) {
  const io::Tensor& t = oracle().at(name);
  const F m = oracle().matrix<float>(name);
  if (t.shape().size() != 1) return m;
  return Eigen::Map<const F>(m.data(), 1, m.size());
}

bool starts_with(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }

void check_close(const std::string& what, const F& ours, const F& torch_value) {
  CAPTURE(what);
  REQUIRE(ours.rows() == torch_value.rows());
  REQUIRE(ours.cols() == torch_value.cols());
  if (torch_value.size() == 0) return;
  const double scale = torch_value.cwiseAbs().maxCoeff();
  const double diff = (ours - torch_value).cwiseAbs().maxCoeff();
  CAPTURE(scale);
  CAPTURE(diff);
  CHECK(diff <= 1e-5 * scale);
}

ad::Mask mask(const std::string& name) {
  const RowMatrix<std::int64_t> m = oracle().matrix<std::int64_t>(name);
  return (m.array() != 0);
}

// Loads every torch parameter of `prefix` into the store (all must exist in ours with the same shape, and
// ours must have no extra ones), runs `forward` on the recorded inputs, back-propagates the recorded
// cotangent and compares output, input gradients and parameter gradients.
void compare_case(const std::string& prefix, ParameterStore<float>& store, const std::vector<std::string>& inputs,
                  const std::function<Var<float>(Tape<float>&, const std::vector<Var<float>>&)>& forward) {
  const io::TensorFile& file = oracle();
  Index loaded = 0;
  for (const auto& [name, tensor] : file.tensors) {
    if (!starts_with(name, prefix + ".")) continue;
    ad::Parameter<float>* p = store.find(name);
    INFO("torch parameter " << name);
    REQUIRE(p != nullptr);
    const F value = torch_matrix(name);
    REQUIRE(value.rows() == p->value.rows());
    REQUIRE(value.cols() == p->value.cols());
    p->value = value;
    ++loaded;
  }
  CHECK(loaded == store.size());

  Tape<float> tape;
  std::vector<Var<float>> xs;
  for (const auto& n : inputs) xs.push_back(tape.input(file.matrix<float>("input." + prefix + "." + n)));
  const Var<float> out = forward(tape, xs);
  check_close("output." + prefix, out.value(), file.matrix<float>("output." + prefix));
  tape.backward(out, file.matrix<float>("cotangent." + prefix));
  for (std::size_t i = 0; i < inputs.size(); ++i)
    check_close("grad of input " + inputs[i], xs[i].grad(),
                file.matrix<float>("grad.input." + prefix + "." + inputs[i]));
  for (auto& p : store) check_close("grad of " + p.name, p.grad, torch_matrix("grad." + p.name));
}

nlohmann::json options(const std::string& c) { return nlohmann::json::parse(oracle().meta("case." + c)); }

}  // namespace

TEST_CASE("the oracle file lists the cases this test knows") {
  CHECK(oracle().meta("cases") ==
        "linear,linear_nobias,layer_norm,mlp,embedding,conv1d,mha_self,mha_cross,encoder_post,encoder_pre,"
        "smooth_l1,cross_entropy,gelu_log_softmax");
}

TEST_CASE("Linear matches torch.nn.Linear") {
  for (const std::string c : {"linear", "linear_nobias"}) {
    const auto o = options(c);
    ParameterStore<float> store;
    Rng rng(1);
    Linear<float> lin(store, c, o["in"], o["out"], rng, o["bias"].get<bool>());
    compare_case(c, store, {"x"}, [&](Tape<float>& t, const auto& x) { return lin.forward(t, x[0]); });
  }
}

TEST_CASE("LayerNorm matches torch.nn.LayerNorm") {
  ParameterStore<float> store;
  LayerNorm<float> ln(store, "layer_norm", options("layer_norm")["dim"]);
  compare_case("layer_norm", store, {"x"}, [&](Tape<float>& t, const auto& x) { return ln.forward(t, x[0]); });
}

TEST_CASE("MLP matches a torch ModuleList MLP with LayerNorm and GELU") {
  const auto o = options("mlp");
  ParameterStore<float> store;
  Rng rng(2);
  MLP<float> mlp(store, "mlp",
                 {.in = o["in"], .hidden = o["hidden"], .out = o["out"], .depth = o["depth"],
                  .activation = Activation::GELU, .layer_norm = o["layer_norm"]},
                 rng);
  compare_case("mlp", store, {"x"}, [&](Tape<float>& t, const auto& x) { return mlp.forward(t, x[0]); });
}

TEST_CASE("Embedding matches torch.nn.Embedding (repeated indices accumulate)") {
  const auto o = options("embedding");
  ParameterStore<float> store;
  Rng rng(3);
  Embedding<float> emb(store, "embedding", o["num"], o["dim"], rng);
  const auto ids = oracle().at("index.embedding.ids").values<std::int64_t>();
  compare_case("embedding", store, {}, [&](Tape<float>& t, const auto&) { return emb.forward(t, ids); });
}

TEST_CASE("Conv1dK1 matches torch.nn.Conv1d(kernel_size=1)") {
  const auto o = options("conv1d");
  ParameterStore<float> store;
  Rng rng(4);
  Conv1dK1<float> conv(store, "conv1d", o["in"], o["out"], rng);
  compare_case("conv1d", store, {"x"}, [&](Tape<float>& t, const auto& x) { return conv.forward(t, x[0]); });
}

TEST_CASE("MultiHeadAttention matches torch.nn.MultiheadAttention (batch_first, masks)") {
  {
    const auto o = options("mha_self");
    ParameterStore<float> store;
    Rng rng(5);
    MultiHeadAttention<float> mha(store, "mha_self", o["embed_dim"], o["heads"], rng);
    const ad::Mask kpm = mask("mask.mha_self.key_padding"), am = mask("mask.mha_self.attention");
    const Index batch = o["batch"];
    compare_case("mha_self", store, {"x"},
                 [&](Tape<float>& t, const auto& x) { return mha.forward(t, x[0], x[0], x[0], batch, {&kpm, &am}); });
  }
  {
    const auto o = options("mha_cross");
    ParameterStore<float> store;
    Rng rng(6);
    MultiHeadAttention<float> mha(store, "mha_cross", o["embed_dim"], o["heads"], rng);
    const ad::Mask kpm = mask("mask.mha_cross.key_padding");
    const Index batch = o["batch"];
    compare_case("mha_cross", store, {"q", "k", "v"}, [&](Tape<float>& t, const auto& x) {
      return mha.forward(t, x[0], x[1], x[2], batch, {&kpm, nullptr});
    });
  }
}

TEST_CASE("TransformerEncoderLayer matches torch (post-norm ReLU, pre-norm GELU)") {
  for (const std::string c : {"encoder_post", "encoder_pre"}) {
    CAPTURE(c);
    const auto o = options(c);
    ParameterStore<float> store;
    Rng rng(7);
    TransformerEncoderLayer<float> layer(
        store, c,
        {.d_model = o["d_model"], .num_heads = o["heads"], .dim_feedforward = o["ff"],
         .activation = o["activation"] == "gelu" ? Activation::GELU : Activation::ReLU,
         .norm_first = o["norm_first"]},
        rng);
    const ad::Mask kpm = mask("mask." + c + ".key_padding");
    const Index batch = o["batch"];
    // No dropout generator: eval mode, as torch's side.
    compare_case(c, store, {"x"},
                 [&](Tape<float>& t, const auto& x) { return layer.forward(t, x[0], batch, {&kpm, nullptr}); });
  }
}

TEST_CASE("smooth L1, cross-entropy, GELU and log-softmax match torch.nn.functional") {
  ParameterStore<float> none;
  const float beta = options("smooth_l1")["beta"].get<float>();
  compare_case("smooth_l1", none, {"a", "b"},
               [&](Tape<float>&, const auto& x) { return ad::smooth_l1(x[0], x[1], beta); });
  const auto targets = oracle().at("index.cross_entropy.targets").values<std::int64_t>();
  compare_case("cross_entropy", none, {"logits"},
               [&](Tape<float>&, const auto& x) { return ad::cross_entropy(x[0], targets); });
  compare_case("gelu_log_softmax", none, {"x"},
               [&](Tape<float>&, const auto& x) { return ad::log_softmax_rows(ad::gelu(x[0])); });
}
