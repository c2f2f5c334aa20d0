#include <doctest/doctest.h>

#include "core_fixtures.hpp"

using namespace dyngraph;
using namespace core_test;

struct Orphan { static constexpr std::string_view name = "orphan"; };
using WithOrphan = Schema<NodeTypes<Agent, Orphan>, Relations<AgentNear>>;
using OneType = Schema<NodeTypes<Agent>, Relations<AgentNear>>;
using NoRelations = Schema<NodeTypes<Lane>, Relations<>>;

// Compile-time queries.
static_assert(Traffic::num_node_types == 2 && Traffic::num_relations == 3);
static_assert(Traffic::node_index<Lane>() == 1);
static_assert(Traffic::relation_index<LaneNext>() == 2);
static_assert(std::is_same_v<Traffic::relations_into<Agent>, TypeList<AgentNear, LaneToAgent>>);
static_assert(std::is_same_v<Traffic::relations_into<Lane>, TypeList<LaneNext>>);
static_assert(std::is_same_v<Traffic::relations_from<Lane>, TypeList<LaneToAgent, LaneNext>>);
static_assert(Traffic::has_node_type<Agent> && !Traffic::has_node_type<Orphan>);
static_assert(!WithOrphan::is_destination<Orphan> && WithOrphan::is_destination<Agent>);
static_assert(NoRelations::num_relations == 0 && !NoRelations::is_destination<Lane>);
static_assert(SchemaType<Traffic> && !SchemaType<int>);
static_assert(RelationType<AgentNear> && !RelationType<Agent>);

TEST_CASE("schema metadata gives runtime names in schema order") {
  const Metadata m = Traffic::metadata();
  CHECK(m.node_types == std::vector<std::string>{"agent", "lane"});
  REQUIRE(m.relations.size() == 3);
  CHECK(m.relations[1] == std::array<std::string, 3>{"lane", "candidate", "agent"});
  CHECK(LaneToAgent::name() == "lane->candidate->agent");
  CHECK(Traffic::node_index_by_name("lane") == 1);
  CHECK(Traffic::node_index_by_name("lan") == Traffic::num_node_types);
  CHECK(WithOrphan::unused_destinations() == std::vector<std::string>{"orphan"});
  CHECK(Traffic::unused_destinations().empty());
}

static_assert(Traffic::type_names() == std::array<std::string_view, 2>{"agent", "lane"});

TEST_CASE("relation_types gives each relation's name and its source and destination type indices") {
  const auto rt = Traffic::relation_types();
  REQUIRE(rt.size() == 3);
  CHECK(rt[0].name == "agent->near->agent");
  CHECK((rt[0].src_type == 0 && rt[0].dst_type == 0));
  CHECK(rt[1].name == "lane->candidate->agent");
  CHECK((rt[1].src_type == 1 && rt[1].dst_type == 0));
  CHECK(rt[2].name == "lane->next->lane");
  CHECK((rt[2].src_type == 1 && rt[2].dst_type == 1));
  CHECK(NoRelations::relation_types().empty());
}

TEST_CASE("for_each visits every type in order") {
  std::vector<std::string> seen;
  Traffic::for_each_relation([&](auto tag) { seen.push_back(decltype(tag)::type::name()); });
  CHECK(seen == std::vector<std::string>{"agent->near->agent", "lane->candidate->agent", "lane->next->lane"});
  int n = 0;
  for_each_type(Traffic::relations_into<Agent>{}, [&](auto) { ++n; });
  CHECK(n == 2);
}

TEST_CASE("degenerate schemas: one node type, no relations") {
  HeteroGraph<OneType, float> g;
  g.set_nodes<Agent>(NodeStore<float>::with_coordinates(coords({{0, 0}, {1, 0}})));
  const std::vector<Index> src{1}, dst{0};
  g.set_edges<AgentNear>(RelationStore<float>::from_edges(2, 2, src, dst));
  g.validate();
  CHECK(g.num_edges<AgentNear>() == 1);
  HeteroGraph<NoRelations, float> h;
  h.validate();
  CHECK(h.num_nodes<Lane>() == 0);
}
