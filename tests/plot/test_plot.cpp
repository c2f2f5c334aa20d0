// SVG figures: well-formed XML (parsed with pugixml) with the expected numbers of lanes, boxes, histories,
// ground-truth paths, predicted paths and 'x' markers; the world-to-pixel mapping; dynamic-graph panels.
#include <doctest/doctest.h>

#include <pugixml.hpp>

#include <sstream>
#include <string>

#include "dyngraph/forecast/baselines.hpp"
#include "dyngraph/forecast/plot.hpp"
#include "metrics/scenario_builders.hpp"
#include "test_support.hpp"

using namespace dyngraph;
using namespace dyngraph::forecast;
using namespace dyngraph::forecast::plot;
using dyngraph::testing::make_scenario;
using dyngraph::testing::straight_agent;

namespace {

bool has_class(const pugi::xml_node& n, const std::string& cls) {
  std::istringstream words(n.attribute("class").as_string());
  for (std::string w; words >> w;)
    if (w == cls) return true;
  return false;
}

std::size_t count_class(const pugi::xml_node& root, const std::string& cls) {
  std::size_t n = 0;
  for (pugi::xml_node child : root.children()) {
    if (has_class(child, cls)) ++n;
    n += count_class(child, cls);
  }
  return n;
}

pugi::xml_document parse_svg(const std::string& svg) {
  pugi::xml_document doc;
  const pugi::xml_parse_result ok = doc.load_string(svg.c_str());
  REQUIRE_MESSAGE(ok, ok.description());
  REQUIRE(std::string(doc.document_element().name()) == "svg");
  return doc;
}

Lane lane(std::int64_t id, double y) {
  Lane l;
  l.id = id;
  l.centerline.resize(3, 2);
  l.centerline << -50, y, 0, y, 50, y;
  l.left.points.resize(2, 2);
  l.left.points << -50, y + 1.75, 50, y + 1.75;
  l.left.mark = LaneMark::Dashed;
  l.right.points.resize(2, 2);
  l.right.points << -50, y - 1.75, 50, y - 1.75;
  l.right.mark = LaneMark::RoadBorder;
  return l;
}

Scenario plotted_scene() {
  const TimeSplit split = TimeSplit::interaction();
  Scenario s = make_scenario("12", {straight_agent("1", -20, 0, 8, 0, split), straight_agent("2", 10, 3.5, -6, 0, split),
                                    straight_agent("P1", 0, 10, 0, -1, split, 0, 0, AgentType::PedestrianOrBicycle)});
  s.location = "DR_Test";
  s.agents[2].valid[0] = 0;
  auto map = std::make_shared<LaneMap>();
  map->name = "test";
  map->lanes = {lane(1, 0), lane(2, 3.5), lane(3, 500)};  // lane 3 is far outside the view
  map->validate();
  s.map = map;
  return s;
}

}  // namespace

TEST_CASE("scenario figure without a prediction") {
  const Scenario s = plotted_scene();
  const std::string svg = scenario_figure(s, nullptr).str();
  const pugi::xml_document doc = parse_svg(svg);
  const pugi::xml_node root = doc.document_element();
  CHECK(count_class(root, "lane-centerline") == 2);
  CHECK(count_class(root, "lane-bound") == 4);
  CHECK(count_class(root, "agent-box") == 3);
  CHECK(count_class(root, "history") == 3);
  CHECK(count_class(root, "ground-truth") == 2);  // the two cars (default targets: vehicles)
  CHECK(count_class(root, "prediction") == 0);
  CHECK(svg.find("DR_Test case 12") != std::string::npos);
}

TEST_CASE("scenario figure with K joint modes: one path and one 'x' per mode and agent") {
  const Scenario s = plotted_scene();
  const Prediction p = KinematicPredictor{}.predict(s);
  REQUIRE(p.num_agents() == 2);
  pugi::xml_document doc = parse_svg(scenario_figure(s, &p).str());
  pugi::xml_node root = doc.document_element();
  CHECK(count_class(root, "prediction") == 12);
  CHECK(count_class(root, "endpoint") == 12);
  for (int k = 0; k < 6; ++k) CHECK(count_class(root, "mode-" + std::to_string(k)) == 4);
  ScenarioFigureOptions three;
  three.max_modes = 3;
  doc = parse_svg(scenario_figure(s, &p, three).str());
  root = doc.document_element();
  CHECK(count_class(root, "prediction") == 6);
  CHECK(count_class(root, "endpoint") == 6);
  CHECK(count_class(root, "mode-3") == 0);
}

TEST_CASE("panels map metres to pixels with y up and a uniform scale") {
  SvgPanel panel(0, 100, 50, 400, 200, WorldBox{0, 0, 10, 10});
  CHECK(panel.scale() == doctest::Approx(20.0));  // limited by the height
  CHECK(panel.px(5) == doctest::Approx(300.0));
  CHECK(panel.py(5) == doctest::Approx(150.0));
  CHECK(panel.py(10) == doctest::Approx(50.0));   // top
  CHECK(panel.px(0) == doctest::Approx(200.0));
  // The end marker of an endpoint is centred on its world point.
  SvgFigure fig(400, 200);
  fig.add_panel(0, 0, 400, 200, WorldBox{0, 0, 10, 10}).cross(5, 5, 4, "#000", 1, "endpoint");
  const pugi::xml_document doc = parse_svg(fig.str());
  const std::string d = doc.select_node("//path[@class='endpoint']").node().attribute("d").as_string();
  CHECK(d == "M196.00 96.00 L204.00 104.00 M196.00 104.00 L204.00 96.00");
}

TEST_CASE("text is escaped") {
  SvgFigure fig(100, 100);
  fig.add_panel(0, 0, 100, 100, WorldBox{0, 0, 1, 1}).overlay_label(1, 1, "a<b & \"c\"");
  const pugi::xml_document doc = parse_svg(fig.str());
  CHECK(std::string(doc.select_node("//text[@class='label']").node().child_value()) == "a<b & \"c\"");
}

TEST_CASE("dynamic graph figure: one panel per snapshot with its nodes and edges") {
  std::vector<GraphSnapshotView> snaps(4);
  for (std::size_t i = 0; i < snaps.size(); ++i) {
    GraphSnapshotView& g = snaps[i];
    g.agent_positions.resize(3, 2);
    g.agent_positions << 0.0 + 5.0 * static_cast<double>(i), 0, 10, 4, 20, -3;
    g.lane_positions.resize(2, 2);
    g.lane_positions << 0, 2, 15, 2;
    g.agent_agent_edges = {{0, 1}, {1, 0}, {1, 2}};
    g.lane_agent_edges = {{0, 0}, {1, 1}, {1, 2}, {0, 1}};
    if (i == 3) g.agent_agent_edges.pop_back();
  }
  const pugi::xml_document doc = parse_svg(dynamic_graph_figure(snaps, nullptr).str());
  const pugi::xml_node root = doc.document_element();
  CHECK(count_class(root, "panel") == 4);
  CHECK(count_class(root, "agent-node") == 12);
  CHECK(count_class(root, "lane-node") == 8);
  CHECK(count_class(root, "agent-agent-edge") == 11);
  CHECK(count_class(root, "lane-agent-edge") == 16);
  CHECK(root.attribute("width").as_double() == doctest::Approx(3 * 420.0));
  CHECK(root.attribute("height").as_double() == doctest::Approx(2 * 360.0));
  snaps[2].lane_agent_edges.push_back({2, 0});
  CHECK_THROWS_WITH_AS(dynamic_graph_figure(snaps, nullptr),
                       "dynamic graph figure: snapshot 2 lane-agent edge 4 (2, 0) is out of range", Error);
}

TEST_CASE("snapshots from a prediction follow ProgD's decoder graphs") {
  const Scenario s = plotted_scene();
  const Prediction p = ConstantVelocityPredictor{}.predict(s);
  const std::vector<GraphSnapshotView> snaps = snapshots_from_prediction(s, p, 0, 10);
  REQUIRE(snaps.size() == 3);
  CHECK(snaps[0].agent_positions(0, 0) == doctest::Approx(-20 + 0.8 * 9));  // the present
  CHECK(snaps[1].agent_positions(0, 0) == doctest::Approx(-20 + 0.8 * 19)); // 1 s later
  CHECK(snaps[2].agent_agent_edges.size() == 2);                            // both directions
  // Lane nodes: 2 segments per lane, midpoints at x = -25 and 25; agent 1 at x = -12.8, y = 0 is within L1 15 m of
  // (-25, 0) (12.2) and (-25, 3.5) (15.7, not).
  bool near = false, far = false;
  for (const auto& e : snaps[0].lane_agent_edges)
    if (e[1] == 0) {
      const double lx = snaps[0].lane_positions(e[0], 0), ly = snaps[0].lane_positions(e[0], 1);
      near = near || (lx == -25 && ly == 0);
      far = far || (lx == -25 && ly == 3.5);
    }
  CHECK(near);
  CHECK_FALSE(far);
  const pugi::xml_document doc = parse_svg(dynamic_graph_figure(snaps, s.map.get()).str());
  CHECK(count_class(doc.document_element(), "panel") == 3);
}
