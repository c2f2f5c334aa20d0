// Edge geometry: the receiver frame, the position scale, and how the layers use them.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>

#include "dyngraph/autodiff.hpp"
#include "dyngraph/mp.hpp"
#include "mp_fixtures.hpp"

using namespace dyngraph;
using namespace mp_test;

namespace {

RowMatrix<double> heading_of(double degrees) {
  const double a = degrees * 3.14159265358979323846 / 180.0;
  return (RowMatrix<double>(1, 2) << std::cos(a), std::sin(a)).finished();
}

// The graph with every coordinate and heading rotated by `degrees` about the origin.
HeteroGraph<Scene, double> rotated(HeteroGraph<Scene, double> g, double degrees) {
  const RowMatrix<double> r = heading_of(degrees);
  const double c = r(0, 0), s = r(0, 1);
  Scene::for_each_node_type([&](auto tag) {
    auto& nodes = g.nodes<typename decltype(tag)::type>();
    for (Index i = 0; i < nodes.size(); ++i) {
      const double x = nodes.coordinates()(i, 0), y = nodes.coordinates()(i, 1);
      nodes.coordinates()(i, 0) = c * x - s * y;
      nodes.coordinates()(i, 1) = s * x + c * y;
    }
    RowMatrix<double> h = nodes.attribute("heading");
    for (Index i = 0; i < h.rows(); ++i) {
      const double hc = h(i, 0), hs = h(i, 1);
      h(i, 0) = c * hc - s * hs;
      h(i, 1) = s * hc + c * hs;
    }
    nodes.set_attribute("heading", h);
  });
  return g;
}

HeteroGraph<Scene, double> scaled(HeteroGraph<Scene, double> g, double factor) {
  g.nodes<Agent>().coordinates() *= factor;
  g.nodes<Lane>().coordinates() *= factor;
  return g;
}

mp::HeteroConvOptions conv_options(mp::RelativeFrame frame, double position_scale) {
  mp::HeteroConvOptions o;
  o.in_dims = {3, 3};
  o.out_dim = 4;
  o.hidden = 5;
  o.relative_frame = frame;
  o.position_scale = position_scale;
  return o;
}

// Both layers' outputs on g (the GraphTransformer updates agents after HeteroConv), stacked.
RowMatrix<double> both_layers(const HeteroGraph<Scene, double>& g, mp::RelativeFrame frame, double position_scale) {
  ad::ParameterStore<double> store;
  nn::Rng rng(21);
  const mp::HeteroConv<Scene, double> conv(store, "conv", conv_options(frame, position_scale), rng);
  const mp::GraphTransformerLayer<Scene, Agent, double> gt(
      store, "gt", {.d_model = 4, .heads = 2, .relative_frame = frame, .position_scale = position_scale}, rng);
  ad::Tape<double> tape;
  const auto z = conv.forward(tape, g, mp::input_features(tape, g));
  const auto y = gt.forward(tape, g, z);
  RowMatrix<double> out(y.get<Agent>().rows() + y.get<Lane>().rows(), 4);
  out << y.get<Agent>().value(), y.get<Lane>().value();
  return out;
}

}  // namespace

TEST_CASE("relative_positions: map and receiver frames by hand, distance unrotated, position scale") {
  // One receiver at (1, 1); senders at (1, 4) (3 m north), (3, 1) (2 m east) and (2, 2) (north-east).
  Coordinates dst(1, 2), src(3, 2);
  dst << 1, 1;
  src << 1, 4, 3, 1, 2, 2;
  const std::vector<Index> s = {0, 1, 2}, d = {0, 0, 0};
  const auto edges = RelationStore<double>::from_edges(3, 1, s, d);
  const RowMatrix<double> map = mp::relative_positions(edges, src, dst);
  CHECK(max_abs_difference(map, (RowMatrix<double>(3, 3) << 0, 3, 3, 2, 0, 2, 1, 1, std::sqrt(2.0)).finished()) <
        1e-15);
  // Heading 90 degrees (facing north): the north sender is straight ahead, the east one on the right (-y).
  const RowMatrix<double> north = heading_of(90);
  const RowMatrix<double> ahead = mp::relative_positions(edges, src, dst, &north);
  CHECK(max_abs_difference(ahead, (RowMatrix<double>(3, 3) << 3, 0, 3, 0, -2, 2, 1, -1, std::sqrt(2.0)).finished()) <
        1e-15);
  // Heading 45 degrees: the north-east sender is straight ahead at sqrt(2) m; scale 2 m per unit halves all.
  const RowMatrix<double> north_east = heading_of(45);
  const RowMatrix<double> diagonal = mp::relative_positions(edges, src, dst, &north_east, 2.0);
  const double h = std::sqrt(2.0) / 2;
  CHECK(max_abs_difference(diagonal,
                           (RowMatrix<double>(3, 3) << 1.5 * h, 1.5 * h, 1.5, h, -h, 1, h, 0, h).finished()) < 1e-15);
  const RowMatrix<double> wrong(2, 2);
  CHECK_THROWS_WITH_AS(mp::relative_positions(edges, src, dst, &wrong), doctest::Contains("expected 1 x 2"), Error);
}

TEST_CASE("edge_geometry reads the receiver's heading attribute and names the node type when it is bad") {
  auto g = oriented_scene_graph<double>(4, 3, 2, 2, 5, 7);
  const auto& lanes = g.nodes<Lane>();
  const auto& agents = g.nodes<Agent>();
  const RowMatrix<double> want = mp::relative_positions(g.edges<LaneToAgent>(), lanes.coordinates(),
                                                        agents.coordinates(), &agents.attribute("heading"), 3.0);
  CHECK(max_abs_difference(mp::edge_geometry<LaneToAgent>(g, mp::RelativeFrame::receiver, 3.0), want) == 0.0);
  CHECK(max_abs_difference(mp::edge_geometry<LaneToAgent>(g, mp::RelativeFrame::map, 1.0),
                           mp::relative_positions(g.edges<LaneToAgent>(), lanes.coordinates(), agents.coordinates())) ==
        0.0);

  g.nodes<Agent>().set_attribute("heading", RowMatrix<double>::Ones(4, 3));
  CHECK_THROWS_WITH_AS(mp::edge_geometry<LaneToAgent>(g, mp::RelativeFrame::receiver, 1.0),
                       doctest::Contains("node type agent has attribute 'heading' of 4 x 3, expected 4 x 2"), Error);
  g.nodes<Agent>().set_attribute("heading", RowMatrix<double>::Ones(4, 2));
  CHECK_THROWS_WITH_AS(mp::edge_geometry<LaneToAgent>(g, mp::RelativeFrame::receiver, 1.0),
                       doctest::Contains("row 0 of length 1.414"), Error);
  auto bare = scene_graph<double>(4, 3, 2, 2, 5, 7);
  CHECK_THROWS_WITH_AS(mp::edge_geometry<AgentNear>(bare, mp::RelativeFrame::receiver, 1.0),
                       doctest::Contains("node type agent has no attribute 'heading'"), Error);
  // The map frame needs no heading.
  CHECK(mp::edge_geometry<AgentNear>(bare, mp::RelativeFrame::map, 1.0).rows() == bare.edges<AgentNear>().num_edges());
  // The same over the relation's stores (as HeteroConv calls it): the same values, the error naming the given
  // relation and node type.
  CHECK(max_abs_difference(mp::edge_geometry(g.edges<LaneToAgent>(), lanes, agents, mp::RelativeFrame::map, 2.0,
                                             "lane->on->agent", "agent"),
                           mp::relative_positions(g.edges<LaneToAgent>(), lanes.coordinates(), agents.coordinates(),
                                                  static_cast<const RowMatrix<double>*>(nullptr), 2.0)) == 0.0);
  const auto oriented = oriented_scene_graph<double>(4, 3, 2, 2, 5, 7);
  CHECK(max_abs_difference(mp::edge_geometry(oriented.edges<LaneToAgent>(), oriented.nodes<Lane>(),
                                             oriented.nodes<Agent>(), mp::RelativeFrame::receiver, 3.0,
                                             "lane->on->agent", "agent"),
                           want) == 0.0);
  CHECK_THROWS_WITH_AS(mp::edge_geometry(bare.edges<AgentNear>(), bare.nodes<Agent>(), bare.nodes<Agent>(),
                                         mp::RelativeFrame::receiver, 1.0, "agent->near->agent", "agent"),
                       "edge geometry of agent->near->agent in the receiver frame: node type agent has no attribute "
                       "'heading' (N x 2: cos, sin)",
                       Error);
}

TEST_CASE("receiver frame: both layers are invariant to rotating the scene with its headings, the map frame is not") {
  const auto g = oriented_scene_graph<double>(6, 5, 3, 3, 8, 31);
  const auto turned = rotated(g, 70);
  CHECK(max_abs_difference(both_layers(turned, mp::RelativeFrame::receiver, 1.0),
                           both_layers(g, mp::RelativeFrame::receiver, 1.0)) < 1e-12);
  CHECK(max_abs_difference(both_layers(turned, mp::RelativeFrame::map, 1.0),
                           both_layers(g, mp::RelativeFrame::map, 1.0)) > 1e-3);
}

TEST_CASE("position scale: coordinates times s with position_scale = s give the same outputs, in both frames") {
  const auto g = oriented_scene_graph<double>(6, 5, 3, 3, 8, 41);
  for (mp::RelativeFrame frame : {mp::RelativeFrame::map, mp::RelativeFrame::receiver}) {
    CAPTURE(static_cast<int>(frame));
    const RowMatrix<double> unit = both_layers(g, frame, 1.0);
    CHECK(max_abs_difference(both_layers(scaled(g, 3.7), frame, 3.7), unit) < 1e-12);
    CHECK(max_abs_difference(both_layers(scaled(g, 3.7), frame, 1.0), unit) > 1e-3);
  }
}

TEST_CASE("the layers reject a bad position scale and a receiver frame without headings") {
  ad::ParameterStore<double> store;
  nn::Rng rng(1);
  using Conv = mp::HeteroConv<Scene, double>;
  using Transformer = mp::GraphTransformerLayer<Scene, Agent, double>;
  for (double bad : {0.0, -1.0, std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()}) {
    CAPTURE(bad);
    CHECK_THROWS_WITH_AS(Conv(store, "conv", conv_options(mp::RelativeFrame::map, bad), rng),
                         doctest::Contains("position_scale must be finite and > 0"), Error);
    CHECK_THROWS_WITH_AS(Transformer(store, "gt", {.d_model = 4, .position_scale = bad}, rng),
                         doctest::Contains("position_scale must be finite and > 0"), Error);
  }
  auto g = oriented_scene_graph<double>(4, 3, 3, 3, 5, 9);
  RowMatrix<double> no_heading = g.nodes<Lane>().features();
  g.set_nodes<Lane>(NodeStore<double>::with_coordinates(g.nodes<Lane>().coordinates(), no_heading));
  const Conv conv(store, "conv", conv_options(mp::RelativeFrame::receiver, 1.0), rng);
  ad::Tape<double> tape;
  CHECK_THROWS_WITH_AS(conv.forward(tape, g, mp::input_features(tape, g)),
                       doctest::Contains("node type lane has no attribute 'heading'"), Error);
}
