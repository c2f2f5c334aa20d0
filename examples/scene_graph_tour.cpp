// ./dev tour: a dynamic heterogeneous graph built from a traffic scene, printed as a readable summary.
//
// 1. Generate a small synthetic INTERACTION-style data set on disk and read one case back through the real
//    loaders (challenge CSV + lanelet2 .osm with its UTM projection).
// 2. Normalise it to the scene frame, build the lane graph (segment nodes, typed road edges) and each agent's
//    DFS candidate lane nodes.
// 3. Build one snapshot per 1 s interval of the future, as ProgD's decoder does: agents at their position at the
//    interval start, agent->agent edges within a radius, lane->agent edges restricted to the candidates.
// 4. Show agents coming and going, degrees, Boost.Graph connected components, and the batch of all snapshots.
//
// usage: scene_graph_tour [--seed S] [--out DIR]
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <string_view>

#include <boost/graph/connected_components.hpp>

#include <dyngraph/forecast.hpp>

namespace fc = dyngraph::forecast;
using dyngraph::Index;

struct Agent { static constexpr std::string_view name = "agent"; };
struct Near { static constexpr std::string_view name = "near"; };
struct Candidate { static constexpr std::string_view name = "candidate"; };
using AgentNear = dyngraph::Relation<Agent, Near, Agent>;
using LaneToAgent = dyngraph::Relation<fc::LaneNode, Candidate, Agent>;
using SceneSchema =
    dyngraph::Schema<dyngraph::NodeTypes<Agent, fc::LaneNode>,
                     dyngraph::Relations<AgentNear, LaneToAgent, fc::LanePredecessor, fc::LaneSuccessor, fc::LaneLeft,
                                         fc::LaneRight>>;
using SceneGraph = dyngraph::HeteroGraph<SceneSchema>;

namespace {

constexpr double kAgentRadius = 30.0;  // metres, agent->agent edges
constexpr double kLaneRadiusL1 = 15.0; // metres (L1), lane->agent edges among the DFS candidates
constexpr Index kStepsPerSnapshot = 10;

std::string fmt(double x, int digits = 1) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}

// The snapshot whose agents are those valid at `step`, at their positions then.
SceneGraph snapshot_at(const fc::Scenario& sc, const fc::LaneGraph& lanes, const dyngraph::CandidateLists& cand,
                       Index step) {
  std::vector<dyngraph::NodeId> ids;
  std::vector<Index> agent_rows;
  for (Index a = 0; a < sc.num_agents(); ++a)
    if (sc.agents[static_cast<std::size_t>(a)].is_valid(step)) {
      ids.push_back(a);
      agent_rows.push_back(a);
    }
  dyngraph::Coordinates xy(static_cast<Index>(ids.size()), 2);
  dyngraph::RowMatrix<float> features(xy.rows(), 2);
  dyngraph::CandidateLists restricted;
  restricted.offsets.push_back(0);
  for (Index i = 0; i < xy.rows(); ++i) {
    const fc::Agent& agent = sc.agents[static_cast<std::size_t>(agent_rows[static_cast<std::size_t>(i)])];
    const fc::AgentState& s = agent.at(step);
    xy.row(i) << s.x, s.y;
    features.row(i) << static_cast<float>(s.vx), static_cast<float>(s.vy);
    const auto list = cand.list(agent_rows[static_cast<std::size_t>(i)]);
    restricted.indices.insert(restricted.indices.end(), list.begin(), list.end());
    restricted.offsets.push_back(static_cast<Index>(restricted.indices.size()));
  }
  SceneGraph g;
  fc::assign_lane_graph(g, lanes);
  g.set_nodes<Agent>(dyngraph::NodeStore<float>(ids, xy, features));
  const auto near = dyngraph::radius_edges(xy, {.radius = kAgentRadius}, dyngraph::SelfLoops::excluded);
  g.set_edges<AgentNear>(dyngraph::to_relation_store<float>(near));
  const auto on_lane = dyngraph::candidate_radius_edges(lanes.centers, xy, restricted,
                                                        {.radius = kLaneRadiusL1, .metric = dyngraph::Metric::l1});
  g.set_edges<LaneToAgent>(dyngraph::to_relation_store<float>(on_lane));
  g.validate();
  return g;
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t seed = 7;
  std::filesystem::path out = std::filesystem::temp_directory_path() / "dyngraph-demo";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--seed") seed = std::stoull(argv[i + 1]);
    else if (a == "--out") out = argv[i + 1];
  }
  try {
    // 1. Data on disk, read back through the real loaders.
    fc::synthetic::DatasetOptions options;
    options.cases = 24;
    options.seed = seed;
    options.kinds = {fc::synthetic::MapKind::Intersection};
    const auto files = fc::synthetic::write_dataset(out, options);
    std::filesystem::path csv, osm;
    for (const auto& f : files) {
      if (f.path.extension() == ".osm") osm = out / f.path;
      if (f.path.string().find("train") != std::string::npos) csv = out / f.path;
    }
    auto map = std::make_shared<const fc::LaneMap>(fc::interaction::read_lanelet2_osm(osm));
    auto cases = fc::interaction::read_challenge_csv(csv).cases;
    auto busiest = std::max_element(cases.begin(), cases.end(),
                                    [](const auto& a, const auto& b) { return a.num_agents() < b.num_agents(); });
    fc::Scenario world = *busiest;
    world.map = map;
    std::cout << "data set  " << out.string() << ": " << files.size() << " files; read " << cases.size()
              << " cases from " << csv.filename().string() << " and map " << osm.filename().string() << " ("
              << map->lanes.size() << " lanes, " << map->crosswalks.size() << " crosswalks)\n";

    // 2. Scene frame, lane graph, DFS candidates.
    const fc::SceneFrame frame = fc::interaction_scene_frame(world);
    const fc::Scenario sc = frame.scenario(world);
    const fc::LaneGraph lanes = fc::build_lane_graph(*sc.map);
    const dyngraph::bgl::RoadGraph road = fc::to_road_graph(lanes);
    const dyngraph::CandidateLists cand = fc::lane_candidates(lanes, road, sc);
    std::cout << "case      " << sc.id << " of " << sc.location << ": " << sc.num_agents() << " agents over "
              << sc.num_steps() << " steps (" << sc.split.observed_steps << " observed + " << sc.split.future_steps
              << " future at " << fmt(1.0 / sc.split.dt, 0) << " Hz)\n";
    std::cout << "frame     scene origin (" << fmt(frame.origin.x()) << ", " << fmt(frame.origin.y())
              << ") m in the map frame, rotated by " << fmt(frame.theta, 3) << " rad\n";
    Index road_edges = 0;
    for (const auto& e : lanes.edges) road_edges += e.size();
    std::cout << "lanes     " << lanes.num_nodes() << " lane nodes on " << lanes.num_lanes() << " lanes, "
              << road_edges << " road edges (predecessor " << lanes.edges_of(fc::RoadEdgeType::Predecessor).size()
              << ", successor " << lanes.edges_of(fc::RoadEdgeType::Successor).size() << ", left "
              << lanes.edges_of(fc::RoadEdgeType::Left).size() << ", right "
              << lanes.edges_of(fc::RoadEdgeType::Right).size() << ")\n";
    std::cout << "DFS       " << cand.indices.size() << " candidate lane nodes over " << cand.num_lists()
              << " agents, computed at t = 0 (mean " << fmt(cand.num_lists() ? double(cand.indices.size()) / double(cand.num_lists()) : 0)
              << " per agent)\n\n";

    // 3. One snapshot per interval: coordinates at t = tau (p - 1), i.e. the present step and every tau after.
    dyngraph::SnapshotSequence<SceneSchema> seq;
    const Index present = sc.split.present_step();
    for (Index first = present; first + kStepsPerSnapshot <= sc.num_steps(); first += kStepsPerSnapshot)
      seq.push_back(snapshot_at(sc, lanes, cand, first), {first + 1, first + kStepsPerSnapshot});

    std::cout << "snapshot  steps    agents  entered  left  agent->agent  lane->agent  isolated  components\n";
    for (const auto& snap : seq) {
      const Index p = snap.index();
      const auto align = p > 0 ? seq.align<Agent>(p - 1, p) : dyngraph::NodeAlignment{};
      const auto& near = snap.edges<AgentNear>();
      Index isolated = 0;
      for (Index d = 0; d < near.num_dst(); ++d)
        if (near.in_degree(d) == 0 && snap.edges<LaneToAgent>().in_degree(d) == 0) ++isolated;
      const auto view = dyngraph::bgl::relation_view<AgentNear, dyngraph::bgl::Direction::undirected>(snap);
      std::vector<int> component(static_cast<std::size_t>(snap.num_nodes<Agent>()));
      const int components = component.empty() ? 0 : boost::connected_components(view, component.data());
      std::printf("%-9lld %3lld-%-3lld  %6lld  %7zu  %4zu  %12lld  %11lld  %8lld  %10d\n", static_cast<long long>(p),
                  static_cast<long long>(snap.interval().first_step), static_cast<long long>(snap.interval().last_step),
                  static_cast<long long>(snap.num_nodes<Agent>()), align.entered.size(), align.left.size(),
                  static_cast<long long>(near.num_edges()), static_cast<long long>(snap.num_edges<LaneToAgent>()),
                  static_cast<long long>(isolated), components);
    }

    // 4. All snapshots as one batch, as a model would consume them.
    const auto batch = dyngraph::collate(seq.view());
    std::cout << "\nbatch     " << batch.num_graphs() << " snapshots -> one graph of "
              << batch.graph.num_nodes<Agent>() << " agent and " << batch.graph.num_nodes<fc::LaneNode>()
              << " lane nodes, " << batch.graph.num_edges<AgentNear>() << " agent->agent and "
              << batch.graph.num_edges<LaneToAgent>() << " lane->agent edges\n";
    std::cout << "schema    ";
    for (const auto& r : SceneSchema::metadata().relations) std::cout << r[0] << "-" << r[1] << "->" << r[2] << "  ";
    std::cout << "\n";
  } catch (const std::exception& e) {
    std::cerr << "scene_graph_tour: " << e.what() << "\n";
    return 1;
  }
}
