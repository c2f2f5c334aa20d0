// Uses an installed dyngraph through find_package(dyngraph) and prints "consumer ok" on success.
#include <iostream>
#include <string_view>

#include <dyngraph/dyngraph.hpp>

struct Particle { static constexpr std::string_view name = "particle"; };
struct Near { static constexpr std::string_view name = "near"; };
using ParticleNear = dyngraph::Relation<Particle, Near, Particle>;
using Schema = dyngraph::Schema<dyngraph::NodeTypes<Particle>, dyngraph::Relations<ParticleNear>>;

int main() {
  dyngraph::Coordinates xy(3, 2);
  xy << 0, 0, 1, 0, 5, 5;
  dyngraph::HeteroGraph<Schema> g;
  g.set_nodes<Particle>(dyngraph::NodeStore<float>::with_coordinates(xy));
  const std::vector<dyngraph::Index> src{0, 1}, dst{1, 0};
  g.set_edges<ParticleNear>(dyngraph::RelationStore<float>::from_edges(3, 3, src, dst));
  g.validate();
  if (g.num_edges<ParticleNear>() != 2 || g.edges<ParticleNear>().in_degree(2) != 0) return 1;
  std::cout << "consumer ok: " << ParticleNear::name() << " has " << g.num_edges<ParticleNear>() << " edges\n";
}
