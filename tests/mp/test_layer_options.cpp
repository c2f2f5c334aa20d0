// HeteroConv's updated_types and edge-attribute checks, and both layers on a batch of graphs.
#include <doctest/doctest.h>

#include <string>

#include "dyngraph/autodiff.hpp"
#include "dyngraph/edges.hpp"
#include "dyngraph/mp.hpp"
#include "mp_fixtures.hpp"

using namespace dyngraph;
using namespace mp_test;
using mp::Aggregation;

namespace {

HeteroGraph<Decoder, double> decoder_graph(std::uint64_t seed) {
  const auto scene = scene_graph<double>(5, 4, 3, 2, 8, seed);
  HeteroGraph<Decoder, double> g;
  g.set_nodes<Agent>(scene.nodes<Agent>());
  g.set_nodes<Lane>(scene.nodes<Lane>());
  g.set_edges<AgentNear>(scene.edges<AgentNear>());
  g.set_edges<LaneToAgent>(scene.edges<LaneToAgent>());
  return g;
}

mp::HeteroConvOptions decoder_options(std::vector<bool> updated_types) {
  mp::HeteroConvOptions o;
  o.in_dims = {3, 2};
  o.out_dim = 4;
  o.hidden = 5;
  o.updated_types = std::move(updated_types);
  return o;
}

// A relation store of agents 0 <- 1, 2 <- 0 (or none) with the distance column to_relation_store adds.
RelationStore<double> with_distance_column(bool with_edges) {
  EdgeList list;
  list.num_src = list.num_dst = 3;
  if (with_edges) {
    list.src = {1, 0};
    list.dst = {0, 2};
    list.distance = {1.0, 2.0};
  }
  return to_relation_store<double>(list, DistanceAttribute::metres);
}

}  // namespace

TEST_CASE("updated_types: a type that only sends gets no self parameters and its output is its input") {
  const auto g = decoder_graph(3);
  ad::ParameterStore<double> store, full_store;
  nn::Rng rng(1);
  const mp::HeteroConv<Decoder, double> conv(store, "conv", decoder_options({true, false}), rng);
  const mp::HeteroConv<Decoder, double> full(full_store, "conv", decoder_options({}), rng);
  for (const auto& p : store) {
    CAPTURE(p.name);
    CHECK(p.name.rfind("conv.self.lane", 0) != 0);
    full_store.at(p.name).value = p.value;  // the same weights for every parameter both layers have
  }
  CHECK(store.contains("conv.self.agent.layers.0.weight"));
  CHECK(full_store.contains("conv.self.lane.layers.0.weight"));

  ad::Tape<double> tape;
  const auto x = mp::input_features(tape, g);
  const auto y = conv.forward(tape, g, x);
  CHECK(y.get<Lane>().id == x.get<Lane>().id);
  const auto y_full = full.forward(tape, g, x);
  CHECK(max_abs_difference(y.get<Agent>().value(), y_full.get<Agent>().value()) == 0.0);
  CHECK(y_full.get<Lane>().cols() == 4);  // the updated lane output, which `conv` does not compute

  using SceneConv = mp::HeteroConv<Scene, double>;
  using DecoderConv = mp::HeteroConv<Decoder, double>;
  mp::HeteroConvOptions scene = decoder_options({true, false});
  CHECK_THROWS_WITH_AS(SceneConv(store, "scene", scene, rng),
                       doctest::Contains("relation lane->next->lane goes into node type lane, which updated_types "
                                         "excludes"),
                       Error);
  CHECK_THROWS_WITH_AS(DecoderConv(store, "other", decoder_options({true, false, true}), rng),
                       doctest::Contains("updated_types has 3 entries, the schema has 2 node types"), Error);
}

TEST_CASE("HeteroConv checks every relation's edge attribute width with or without edges") {
  std::mt19937_64 rng(5);
  HeteroGraph<Homo, double> g;
  g.set_nodes<Agent>(NodeStore<double>::with_coordinates(random_coords(3, rng), random_matrix<double>(3, 2, rng)));
  ad::ParameterStore<double> store;
  nn::Rng init(2);
  for (mp::MessageKind kind : {mp::MessageKind::Mlp, mp::MessageKind::SourceLinear}) {
    mp::HeteroConvOptions o;
    o.in_dims = {2};
    o.out_dim = 2;
    o.relation.message = kind;
    const mp::HeteroConv<Homo, double> conv(store, "conv" + std::to_string(static_cast<int>(kind)), o, init);
    for (bool with_edges : {true, false}) {
      CAPTURE(static_cast<int>(kind));
      CAPTURE(with_edges);
      g.set_edges<AgentNear>(with_distance_column(with_edges));
      ad::Tape<double> tape;
      CHECK_THROWS_WITH_AS(conv.forward(tape, g, mp::input_features(tape, g)),
                           doctest::Contains("relation agent->near->agent has 1 edge attribute columns, expected 0"),
                           Error);
      CHECK_THROWS_WITH_AS(conv.forward(tape, g, mp::input_features(tape, g)),
                           doctest::Contains("to_relation_store(list, DistanceAttribute::none)"), Error);
    }
  }
  // An Mlp message that reads one column: a store with edges must have it; one without edges or columns is
  // indistinguishable from an empty relation and passes.
  mp::HeteroConvOptions o;
  o.in_dims = {2};
  o.out_dim = 2;
  o.relation.edge_attr_dim = 1;
  const mp::HeteroConv<Homo, double> reads_distance(store, "reads", o, init);
  ad::Tape<double> tape;
  g.set_edges<AgentNear>(with_distance_column(true));
  CHECK(reads_distance.forward(tape, g, mp::input_features(tape, g)).get<Agent>().rows() == 3);
  g.set_edges<AgentNear>(RelationStore<double>::from_edges(3, 3, std::vector<Index>{1}, std::vector<Index>{0}));
  CHECK_THROWS_WITH_AS(reads_distance.forward(tape, g, mp::input_features(tape, g)),
                       doctest::Contains("has 0 edge attribute columns, expected 1"), Error);
  g.set_edges<AgentNear>(RelationStore<double>::from_edges(3, 3, std::vector<Index>{}, std::vector<Index>{}));
  CHECK(reads_distance.forward(tape, g, mp::input_features(tape, g)).get<Agent>().rows() == 3);

  o.relation.message = mp::MessageKind::SourceLinear;
  using Conv = mp::HeteroConv<Homo, double>;
  CHECK_THROWS_WITH_AS(Conv(store, "source", o, init), doctest::Contains("SourceLinear messages, which take no edge"),
                       Error);
}

TEST_CASE("HeteroConv and GraphTransformerLayer on collate(graphs) equal the layers per graph (receiver frame)") {
  const Index d = 4;
  std::vector<HeteroGraph<Scene, double>> graphs{oriented_scene_graph<double>(5, 4, d, d, 7, 61, 1),
                                                 oriented_scene_graph<double>(3, 6, d, d, 9, 62, 1),
                                                 oriented_scene_graph<double>(8, 2, d, d, 5, 63, 1)};
  for (const auto& g : graphs)
    Scene::for_each_relation([&](auto tag) { REQUIRE(g.edges<typename decltype(tag)::type>().num_edges() > 0); });
  const auto batch = collate(graphs);

  ad::ParameterStore<double> store;
  nn::Rng rng(7);
  mp::HeteroConvOptions o;
  o.in_dims = {d, d};
  o.out_dim = d;
  o.hidden = 6;
  o.relations = {{Aggregation::Max, mp::MessageKind::Mlp, 1},
                 {Aggregation::Softmax, mp::MessageKind::Mlp, 1},
                 {Aggregation::Mean, mp::MessageKind::Mlp, 1}};
  o.relative_frame = mp::RelativeFrame::receiver;
  o.position_scale = 2.0;
  const mp::HeteroConv<Scene, double> conv(store, "conv", o, rng);
  const mp::GraphTransformerLayer<Scene, Agent, double> gt(
      store, "gt", {.d_model = d, .heads = 2, .relative_frame = mp::RelativeFrame::receiver}, rng);
  auto both = [&](ad::Tape<double>& tape, const HeteroGraph<Scene, double>& g) {
    return gt.forward(tape, g, conv.forward(tape, g, mp::input_features(tape, g)));
  };
  ad::Tape<double> tape;
  const auto together = both(tape, batch.graph);
  for (Index k = 0; k < batch.num_graphs(); ++k) {
    CAPTURE(k);
    const auto alone = both(tape, graphs[static_cast<std::size_t>(k)]);
    CHECK(max_abs_difference(batch.rows_of<Agent>(together.get<Agent>().value(), k), alone.get<Agent>().value()) <
          1e-12);
    CHECK(max_abs_difference(batch.rows_of<Lane>(together.get<Lane>().value(), k), alone.get<Lane>().value()) <
          1e-12);
  }
}
