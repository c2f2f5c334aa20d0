// The layers' split forms (node terms computed once per node, gathered per edge) against the concatenating
// references of reference_layers.hpp: output values, input gradients and every parameter gradient.
#include <doctest/doctest.h>

#include <algorithm>
#include <optional>
#include <vector>

#include "dyngraph/autodiff.hpp"
#include "dyngraph/mp.hpp"
#include "mp_fixtures.hpp"
#include "reference_layers.hpp"

using namespace dyngraph;
using namespace mp_test;
using mp::Aggregation;

namespace {

// Outputs of one forward and the gradients of sum_t <out_t, cotangent_t> (fixed random cotangents).
template <class Scalar>
struct Run {
  std::vector<RowMatrix<Scalar>> outputs, input_grads, parameter_grads;
};

template <class Scalar, class Schema, class Forward>
Run<Scalar> run(ad::ParameterStore<Scalar>& store, const HeteroGraph<Schema, Scalar>& g, Forward forward) {
  store.zero_grad();
  ad::Tape<Scalar> tape;
  mp::NodeFeatures<Schema, Scalar> x;
  for (std::size_t t = 0; t < Schema::num_node_types; ++t) x.at(t) = tape.input(g.nodes_at(t).features());
  const mp::NodeFeatures<Schema, Scalar> y = forward(tape, x);
  std::mt19937_64 rng(99);
  Run<Scalar> r;
  ad::Var<Scalar> loss = tape.constant(RowMatrix<Scalar>::Zero(1, 1));
  for (std::size_t t = 0; t < Schema::num_node_types; ++t) {
    r.outputs.push_back(y.at(t).value());
    const auto cot = tape.constant(random_matrix<Scalar>(y.at(t).rows(), y.at(t).cols(), rng));
    loss = ad::add(loss, ad::sum(ad::mul(y.at(t), cot)));
  }
  tape.backward(loss);
  for (std::size_t t = 0; t < Schema::num_node_types; ++t) r.input_grads.push_back(x.at(t).grad());
  for (const auto& p : store)
    r.parameter_grads.push_back(p.has_grad() ? p.grad : RowMatrix<Scalar>::Zero(p.value.rows(), p.value.cols()));
  return r;
}

// Largest |a - b| over matching matrices, relative to max(1, largest |b|) of each.
template <class Scalar>
double max_relative_difference(const std::vector<RowMatrix<Scalar>>& a, const std::vector<RowMatrix<Scalar>>& b) {
  REQUIRE(a.size() == b.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    REQUIRE(a[k].rows() == b[k].rows());
    REQUIRE(a[k].cols() == b[k].cols());
    if (a[k].size() == 0) continue;
    const double scale = std::max(1.0, static_cast<double>(b[k].cwiseAbs().maxCoeff()));
    worst = std::max(worst, static_cast<double>((a[k] - b[k]).cwiseAbs().maxCoeff()) / scale);
  }
  return worst;
}

// The two forms evaluate the same sums in a different order (x_i W_i^T + x_j W_j^T + r W_r^T instead of one
// dot product over the concatenation, per-node projections instead of per-edge ones), so they agree to a few
// units of rounding of the summands times the layers' gains. Measured: 1.2e-15 in double, 8.4e-7 in float
// (7 float eps); accepted: 1e-12 in double, 5e-6 (~40 float eps) in float.
template <class Scalar>
constexpr double parity_tolerance = sizeof(Scalar) == sizeof(double) ? 1e-12 : 5e-6;

template <class Scalar>
void check_parity(const Run<Scalar>& split, const Run<Scalar>& reference) {
  CHECK(max_relative_difference(split.outputs, reference.outputs) < parity_tolerance<Scalar>);
  CHECK(max_relative_difference(split.input_grads, reference.input_grads) < parity_tolerance<Scalar>);
  CHECK(max_relative_difference(split.parameter_grads, reference.parameter_grads) < parity_tolerance<Scalar>);
}

// HeteroConv `conv` on `g` against the per-row reference with the in-edge mask and the concatenated message
// inputs (reference_layers.hpp), on the same parameters.
template <class Scalar, class Schema, class Conv>
void check_hetero_conv_against_reference(ad::ParameterStore<Scalar>& store, const HeteroGraph<Schema, Scalar>& g,
                                         const Conv& conv) {
  const auto split = run(store, g, [&](ad::Tape<Scalar>& t, const auto& x) { return conv.forward(t, g, x); });
  const auto reference = run(store, g, [&](ad::Tape<Scalar>& t, const auto& x) {
    return mp_reference::hetero_conv(t, store, "conv", conv.options(), g, x);
  });
  check_parity(split, reference);
}

// 3 agent and 4 lane features, hidden 6, messages 5, outputs 4.
mp::HeteroConvOptions scene_conv_options(Aggregation agg, Index edge_attr_dim) {
  mp::HeteroConvOptions o;
  o.in_dims = {3, 4};
  o.out_dim = 4;
  o.message_dim = 5;
  o.hidden = 6;
  o.relation.aggregation = agg;
  o.relation.edge_attr_dim = edge_attr_dim;
  return o;
}

template <class Scalar>
void hetero_conv_parity(Aggregation agg, mp::RelativeFrame frame, Index edge_attr_dim, double position_scale) {
  const auto g = oriented_scene_graph<Scalar>(7, 5, 3, 4, 9, 17, edge_attr_dim, /*isolated=*/2);
  ad::ParameterStore<Scalar> store;
  nn::Rng rng(3);
  mp::HeteroConvOptions o = scene_conv_options(agg, edge_attr_dim);
  o.relative_frame = frame;
  o.position_scale = position_scale;
  const mp::HeteroConv<Scene, Scalar> conv(store, "conv", o, rng);
  check_hetero_conv_against_reference(store, g, conv);
}

// A Decoder graph (lanes only send) whose lane->agent edges read 3 of 9 lanes and reach 3 of 7 agents, and
// whose agent->agent edges skip agent 2: HeteroConv runs the lanes' sender product on the 3 read rows and
// f_r on the reached agents only, the reference on every row with the in-edge mask.
template <class Scalar>
HeteroGraph<Decoder, Scalar> sparse_decoder_graph(Index near_attr_dim, Index lane_attr_dim) {
  std::mt19937_64 rng(31);
  HeteroGraph<Decoder, Scalar> g;
  const Index na = 7, nl = 9;
  g.template set_nodes<Agent>(
      NodeStore<Scalar>::with_coordinates(random_coords(na, rng), random_matrix<Scalar>(na, 3, rng)));
  g.template set_nodes<Lane>(
      NodeStore<Scalar>::with_coordinates(random_coords(nl, rng), random_matrix<Scalar>(nl, 4, rng)));
  g.template nodes<Agent>().set_attribute("heading", random_headings<Scalar>(na, rng));
  g.template set_edges<AgentNear>(random_edges<Scalar>(na, na, 3 * na, rng, /*skip_dst=*/2));
  const std::vector<Index> src{8, 1, 8, 4, 1}, dst{0, 0, 5, 6, 6};
  g.template set_edges<LaneToAgent>(RelationStore<Scalar>::from_edges(nl, na, src, dst));
  g.template edges<AgentNear>().edge_attr() =
      random_matrix<Scalar>(g.template edges<AgentNear>().num_edges(), near_attr_dim, rng);
  g.template edges<LaneToAgent>().edge_attr() = random_matrix<Scalar>(5, lane_attr_dim, rng);
  return g;
}

template <class Scalar>
void sparse_decoder_parity(Aggregation agg, mp::MessageKind message, Index edge_attr_dim) {
  const Index lane_attr_dim = message == mp::MessageKind::Mlp ? edge_attr_dim : 0;
  const auto g = sparse_decoder_graph<Scalar>(edge_attr_dim, lane_attr_dim);
  REQUIRE(mp::has_in_edges(g.template edges<AgentNear>()).minCoeff() == Scalar(0));
  REQUIRE(mp::has_in_edges(g.template edges<LaneToAgent>()).sum() == Scalar(3));
  ad::ParameterStore<Scalar> store;
  nn::Rng rng(8);
  mp::HeteroConvOptions o = scene_conv_options(agg, edge_attr_dim);
  o.updated_types = {true, false};
  o.relative_frame = mp::RelativeFrame::receiver;
  o.relations = {o.relation, o.relation};
  o.relations[1].message = message;
  o.relations[1].edge_attr_dim = lane_attr_dim;
  const mp::HeteroConv<Decoder, Scalar> conv(store, "conv", o, rng);
  check_hetero_conv_against_reference(store, g, conv);
}

// HeteroConv with read rows against the full forward's same rows: the read forward returns rows.size() x out_dim
// per type given rows, the full one is cut to the same rows (ad::gather_rows), so both runs draw the same
// cotangents and the input and parameter gradients must agree too. Scene graph: 7 agents (agent 2 without
// in-edges), 5 lanes; agents read in a shuffled order that includes agent 2, lanes as given.
template <class Scalar>
void read_rows_parity(Aggregation agg, mp::MessageKind lane_message, Index edge_attr_dim,
                      const std::vector<Index>& agent_rows, const std::optional<std::vector<Index>>& lane_rows) {
  const auto g = oriented_scene_graph<Scalar>(7, 5, 3, 4, 9, 17, edge_attr_dim, /*isolated=*/2);
  ad::ParameterStore<Scalar> store;
  nn::Rng rng(6);
  mp::HeteroConvOptions o = scene_conv_options(agg, edge_attr_dim);
  o.relative_frame = mp::RelativeFrame::receiver;
  o.relations = {o.relation, o.relation, o.relation};
  o.relations[1].message = lane_message;  // lane->agent
  if (lane_message == mp::MessageKind::SourceLinear) o.relations[1].edge_attr_dim = 0;
  auto graph = g;
  graph.template edges<LaneToAgent>().edge_attr() =
      g.template edges<LaneToAgent>().edge_attr().leftCols(o.relations[1].edge_attr_dim);
  const mp::HeteroConv<Scene, Scalar> conv(store, "conv", o, rng);
  typename mp::HeteroConv<Scene, Scalar>::ReadRows read{};
  read[0] = agent_rows;
  if (lane_rows) read[1] = *lane_rows;
  const auto rows_only = run(store, graph, [&](ad::Tape<Scalar>& t, const auto& x) { return conv.forward(t, graph, x, read); });
  const auto full = run(store, graph, [&](ad::Tape<Scalar>& t, const auto& x) {
    auto y = conv.forward(t, graph, x);
    y.at(0) = ad::gather_rows(y.at(0), agent_rows);
    if (lane_rows) y.at(1) = ad::gather_rows(y.at(1), *lane_rows);
    return y;
  });
  REQUIRE(rows_only.outputs[0].rows() == static_cast<Index>(agent_rows.size()));
  check_parity(rows_only, full);
}

template <class Scalar>
void graph_transformer_parity(bool self_loops, Index lane_edges, mp::RelativeFrame frame, double position_scale) {
  const Index d = 4;
  const auto g = oriented_scene_graph<Scalar>(6, 5, d, d, lane_edges, 23, 0, /*isolated=*/1);
  ad::ParameterStore<Scalar> store;
  nn::Rng rng(4);
  const mp::GraphTransformerOptions o{.d_model = d,
                                      .heads = 2,
                                      .ff_dim = 6,
                                      .self_loops = self_loops,
                                      .relative_frame = frame,
                                      .position_scale = position_scale};
  const mp::GraphTransformerLayer<Scene, Agent, Scalar> gt(store, "gt", o, rng);
  const auto split = run(store, g, [&](ad::Tape<Scalar>& t, const auto& x) { return gt.forward(t, g, x); });
  const auto reference = run(store, g, [&](ad::Tape<Scalar>& t, const auto& x) {
    return mp_reference::graph_transformer<Scene, Agent>(t, store, "gt", gt.options(), g, x);
  });
  check_parity(split, reference);
}

}  // namespace

TEST_CASE("HeteroConv's split first message layer equals the concatenating form: values and all gradients") {
  for (Aggregation agg : {Aggregation::Sum, Aggregation::Mean, Aggregation::Max, Aggregation::Softmax})
    for (mp::RelativeFrame frame : {mp::RelativeFrame::map, mp::RelativeFrame::receiver})
      for (Index edge_attr_dim : {0, 2}) {
        CAPTURE(mp::aggregation_name(agg));
        CAPTURE(static_cast<int>(frame));
        CAPTURE(edge_attr_dim);
        hetero_conv_parity<double>(agg, frame, edge_attr_dim, 2.5);
        // Max is left out in float: rounding may change which message is the maximum, and so the gradient.
        if (agg != Aggregation::Max) hetero_conv_parity<float>(agg, frame, edge_attr_dim, 1.0);
      }
}

TEST_CASE("HeteroConv on the rows its edges touch (f_r, a sender-only type's product) equals the masked form") {
  for (Aggregation agg : {Aggregation::Sum, Aggregation::Mean, Aggregation::Max, Aggregation::Softmax})
    for (mp::MessageKind message : {mp::MessageKind::Mlp, mp::MessageKind::SourceLinear})
      for (Index edge_attr_dim : {0, 2}) {
        CAPTURE(mp::aggregation_name(agg));
        CAPTURE(static_cast<int>(message));
        CAPTURE(edge_attr_dim);
        sparse_decoder_parity<double>(agg, message, edge_attr_dim);
        // Max is left out in float, as above.
        if (agg != Aggregation::Max) sparse_decoder_parity<float>(agg, message, edge_attr_dim);
      }
}

TEST_CASE("HeteroConv on read rows equals the full forward's rows: values, input and parameter gradients") {
  const std::vector<Index> agents{5, 2, 0, 3};
  const std::vector<std::optional<std::vector<Index>>> lanes{std::nullopt, std::vector<Index>{4, 1},
                                                             std::vector<Index>{}, std::vector<Index>{3, 0, 4, 2, 1}};
  for (Aggregation agg : {Aggregation::Sum, Aggregation::Mean, Aggregation::Max, Aggregation::Softmax})
    for (mp::MessageKind message : {mp::MessageKind::Mlp, mp::MessageKind::SourceLinear})
      for (Index edge_attr_dim : {0, 2})
        for (std::size_t l = 0; l < lanes.size(); ++l) {
          CAPTURE(mp::aggregation_name(agg));
          CAPTURE(static_cast<int>(message));
          CAPTURE(edge_attr_dim);
          CAPTURE(l);
          read_rows_parity<double>(agg, message, edge_attr_dim, agents, lanes[l]);
          // Max is left out in float, as above.
          if (agg != Aggregation::Max) read_rows_parity<float>(agg, message, edge_attr_dim, agents, lanes[l]);
        }
}

TEST_CASE("HeteroConv's read rows must be distinct rows of an updated type") {
  const auto g = oriented_scene_graph<double>(7, 5, 3, 4, 9, 17);
  ad::ParameterStore<double> store;
  nn::Rng rng(6);
  const mp::HeteroConv<Scene, double> conv(store, "conv", scene_conv_options(Aggregation::Max, 0), rng);
  ad::Tape<double> tape;
  const auto x = mp::input_features(tape, g);
  const std::vector<Index> twice{1, 3, 1}, outside{7}, fine{6};
  typename mp::HeteroConv<Scene, double>::ReadRows read{};
  read[0] = twice;
  CHECK_THROWS_WITH_AS(conv.forward(tape, g, x, read), doctest::Contains("listed twice"), Error);
  read[0] = outside;
  CHECK_THROWS_WITH_AS(conv.forward(tape, g, x, read), doctest::Contains("outside [0, 7)"), Error);
  read[0] = fine;
  CHECK(conv.forward(tape, g, x, read).at(0).rows() == 1);

  ad::ParameterStore<double> decoder_store;
  mp::HeteroConvOptions o = scene_conv_options(Aggregation::Max, 0);
  o.updated_types = {true, false};
  const auto dg = sparse_decoder_graph<double>(0, 0);
  const mp::HeteroConv<Decoder, double> decoder_conv(decoder_store, "conv", o, rng);
  typename mp::HeteroConv<Decoder, double>::ReadRows lanes_read{};
  lanes_read[1] = fine;
  CHECK_THROWS_WITH_AS(decoder_conv.forward(tape, dg, mp::input_features(tape, dg), lanes_read),
                       doctest::Contains("not updated"), Error);
}

TEST_CASE("HeteroConv keeps nn::MLP's parameter names and shapes for Mlp messages (checkpoints still load)") {
  ad::ParameterStore<double> store;
  nn::Rng rng(5);
  const mp::HeteroConv<Scene, double> conv(store, "conv", scene_conv_options(Aggregation::Max, 2), rng);
  ad::ParameterStore<double> mlps;
  const nn::MLP<double> near(mlps, "conv.message.agent__near__agent", {3 + 3 + 3 + 2, 6, 5, 2}, rng);
  const nn::MLP<double> on(mlps, "conv.message.lane__on__agent", {3 + 4 + 3 + 2, 6, 5, 2}, rng);
  const nn::MLP<double> next(mlps, "conv.message.lane__next__lane", {4 + 4 + 3 + 2, 6, 5, 2}, rng);
  for (const auto& p : mlps) {
    CAPTURE(p.name);
    REQUIRE(store.contains(p.name));
    CHECK(store.at(p.name).value.rows() == p.value.rows());
    CHECK(store.at(p.name).value.cols() == p.value.cols());
  }
  CHECK(store.at("conv.message.agent__near__agent.layers.0.weight").value.cols() == 11);
}

TEST_CASE("GraphTransformerLayer's per-node keys and values equal per-edge projections: values and gradients") {
  for (int self_loops = 0; self_loops < 2; ++self_loops)
    for (Index lane_edges : {0, 8})
      for (mp::RelativeFrame frame : {mp::RelativeFrame::map, mp::RelativeFrame::receiver}) {
        CAPTURE(self_loops);
        CAPTURE(lane_edges);
        CAPTURE(static_cast<int>(frame));
        graph_transformer_parity<double>(self_loops == 1, lane_edges, frame, 0.5);
        graph_transformer_parity<float>(self_loops == 1, lane_edges, frame, 1.0);
      }
}
