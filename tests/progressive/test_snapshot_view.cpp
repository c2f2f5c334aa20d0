// The recorded snapshots of the scripted decoder drawn with the dynamic-graph figure: snapshot_view and
// snapshot_views hand over exactly the nodes and edges of the chosen relations, and the SVG draws each once.
#include <doctest/doctest.h>

#include <pugixml.hpp>

#include <string>
#include <vector>

#include "dyngraph/forecast/plot/dynamic_graph_figure.hpp"
#include "progressive_fixtures.hpp"

using namespace dyngraph;
using namespace progressive_test;
namespace plot = dyngraph::forecast::plot;

namespace {

std::size_t count_class(const pugi::xml_document& doc, const std::string& cls) {
  return doc.select_nodes(("//*[@class='" + cls + "']").c_str()).size();
}

SnapshotSequence<Scene, double> scripted_sequence() {
  std::vector<Call> log;
  ad::Tape<double> tape;
  return mp::run_progressive(tape, scripted_stages(log), 3, 5, initial_coordinates(), zero_features(tape)).snapshots;
}

}  // namespace

TEST_CASE("snapshot_view hands over the nodes and edges of the chosen relations") {
  const auto seq = scripted_sequence();
  // G'_1 (position 3): particle 1 at x = 2.5, both near edges and the lane edge (fixture comment).
  const plot::GraphSnapshotView v = plot::snapshot_view<ParticleNear, LaneToParticle>(seq[3], "G'2");
  CHECK(v.title == "G'2");
  CHECK(v.agent_positions == seq[3].nodes<Particle>().coordinates());
  CHECK(v.lane_positions == lane_coordinates());
  CHECK(v.agent_agent_edges == std::vector<std::array<Index, 2>>{{1, 0}, {0, 1}});
  CHECK(v.lane_agent_edges == std::vector<std::array<Index, 2>>{{0, 1}});
  // Without a lane relation there are no lane nodes or edges.
  const plot::GraphSnapshotView particles_only = plot::snapshot_view<ParticleNear>(seq[3], "");
  CHECK(particles_only.lane_positions.rows() == 0);
  CHECK(particles_only.lane_agent_edges.empty());
}

TEST_CASE("snapshot_views of a recorded sequence draw every node and edge once") {
  const auto seq = scripted_sequence();
  const auto views = plot::snapshot_views<ParticleNear, LaneToParticle>(
      seq, [](const Snapshot<Scene, double>& s) { return mp::progressive_snapshot_name(s.index()); });
  REQUIRE(views.size() == 6);
  CHECK(views[0].title == "G1");
  CHECK(views[3].title == "G'2");
  CHECK(plot::snapshot_views<ParticleNear>(seq)[2].title == "snapshot 3 (steps 6-10)");
  pugi::xml_document doc;
  REQUIRE(doc.load_string(plot::dynamic_graph_figure(views, nullptr).str().c_str()));
  // Near edges 0, 0, 0, 2, 2, 2; lane edges 0, 1, 1, 1, 0, 0; three particles and one lane node per panel.
  CHECK(count_class(doc, "agent-agent-edge") == 6);
  CHECK(count_class(doc, "lane-agent-edge") == 3);
  CHECK(count_class(doc, "agent-node") == 18);
  CHECK(count_class(doc, "lane-node") == 6);
}
