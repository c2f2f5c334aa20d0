// The data set on disk: written through the INTERACTION CSV and lanelet2 writers, read back through their
// readers, equal to the generated cases and maps; byte-identical for the same options.
#include <doctest/doctest.h>

#include <fstream>
#include <sstream>

#include "dyngraph/forecast/interaction/challenge_csv.hpp"
#include "dyngraph/forecast/interaction/lanelet2_map.hpp"
#include "dyngraph/forecast/synthetic/dataset.hpp"
#include "test_support.hpp"

using namespace dyngraph;
using namespace dyngraph::forecast;
using namespace dyngraph::forecast::synthetic;
namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void check_same_cases(const std::vector<Scenario>& read, const std::vector<Scenario>& made) {
  REQUIRE(read.size() == made.size());
  for (std::size_t c = 0; c < made.size(); ++c) {
    const Scenario &r = read[c], &m = made[c];
    CHECK(r.id == m.id);
    CHECK(r.location == m.location);
    CHECK(r.first_timestamp_s == doctest::Approx(m.first_timestamp_s));
    REQUIRE(r.agents.size() == m.agents.size());
    for (std::size_t i = 0; i < m.agents.size(); ++i) {
      const Agent &a = r.agents[i], &b = m.agents[i];
      CHECK(a.id == b.id);
      CHECK(a.type == b.type);
      REQUIRE(a.valid == b.valid);
      for (Index t = 0; t < m.num_steps(); ++t) {
        if (!b.is_valid(t)) continue;
        // The writer prints the shortest decimal that parses back exactly, so the round trip is exact.
        const AgentState &p = a.at(t), &q = b.at(t);
        CHECK(p.x == q.x);
        CHECK(p.y == q.y);
        CHECK(p.vx == q.vx);
        CHECK(p.vy == q.vy);
        if (b.type == AgentType::Car) {
          CHECK(p.yaw == q.yaw);
          CHECK(p.length == q.length);
          CHECK(p.width == q.width);
        } else {
          CHECK(std::isnan(p.yaw));
        }
      }
    }
  }
}

}  // namespace

TEST_CASE("generate -> write -> read through the INTERACTION readers gives back the same cases and maps") {
  testing::ScratchDir dir("synthetic-dataset");
  DatasetOptions o;
  o.cases = 53;
  o.seed = 9;
  o.val_fraction = 0.25;
  o.test_fraction = 0.1;
  const auto files = write_dataset(dir.path(), o);
  const auto counts = split_counts(o);
  // 53 = 11 + 11 + 11 + 10 + 10; of 11: val round(2.75) = 3, test round(1.1) = 1; of 10: 3 (2.5 rounds up), 1.
  CHECK(counts[0] == std::array<Index, 3>{7, 3, 1});
  CHECK(counts[4] == std::array<Index, 3>{6, 3, 1});
  Index total = 0;
  for (const auto& f : files) total += f.cases;
  CHECK(total == 53);
  for (std::size_t k = 0; k < o.kinds.size(); ++k) {
    const MapKind kind = o.kinds[k];
    CAPTURE(kind_name(kind));
    const RoadNetwork net = make_map(kind);
    const std::string name = map_name(kind);

    const LaneMap map = interaction::read_lanelet2_osm(dir.path() / "maps" / (name + ".osm"));
    CHECK(map.name == name);
    REQUIRE(map.lanes.size() == net.map.lanes.size());
    CHECK(map.crosswalks.size() == net.map.crosswalks.size());
    for (const Lane& made : net.map.lanes) {
      CAPTURE(made.id);
      const Lane* read = map.find(made.id);
      REQUIRE(read != nullptr);
      CHECK(read->left.mark == made.left.mark);
      CHECK(read->right.mark == made.right.mark);
      CHECK(read->left.source_id == made.left.source_id);
      REQUIRE(read->left.points.rows() == made.left.points.rows());
      // Through lat/lon and back (UTM zone 31): sub-millimetre.
      CHECK((read->left.points - made.left.points).cwiseAbs().maxCoeff() < 1e-6);
      CHECK((read->right.points - made.right.points).cwiseAbs().maxCoeff() < 1e-6);
      auto sorted = [](std::vector<std::int64_t> v) {
        std::sort(v.begin(), v.end());
        return v;
      };
      CHECK(sorted(read->successors) == sorted(made.successors));
      CHECK(sorted(read->predecessors) == sorted(made.predecessors));
      CHECK(read->left_neighbor == made.left_neighbor);
      CHECK(read->right_neighbor == made.right_neighbor);
      CHECK(read->can_change_left == made.can_change_left);
      CHECK(read->can_change_right == made.can_change_right);
    }

    const auto map_ptr = std::make_shared<const LaneMap>(net.map);
    const auto train = interaction::read_challenge_csv(dir.path() / "train" / (name + "_train.csv"));
    CHECK(train.kind == interaction::ChallengeKind::TrainVal);
    check_same_cases(train.cases, generate_split(kind, Split::Train, o.seed, counts[k][0], net, map_ptr));
    const auto val = interaction::read_challenge_csv(dir.path() / "val" / (name + "_val.csv"));
    check_same_cases(val.cases, generate_split(kind, Split::Val, o.seed, counts[k][1], net, map_ptr));
    const fs::path obs = dir.path() / "test_multi-agent" / (name + "_obs.csv");
    CHECK(fs::exists(obs) == (counts[k][2] > 0));
    if (fs::exists(obs)) {
      const auto test = interaction::read_challenge_csv(obs);
      CHECK(test.kind == interaction::ChallengeKind::Test);
      const auto made = generate_split(kind, Split::Test, o.seed, counts[k][2], net, map_ptr);
      REQUIRE(test.cases.size() == made.size());
      for (std::size_t c = 0; c < made.size(); ++c)
        for (const Agent& a : made[c].agents) {
          const Agent* r = test.cases[c].find_agent(a.id);
          bool observed = false;
          for (Index t = 0; t < 10; ++t) observed = observed || a.is_valid(t);
          REQUIRE((r != nullptr) == observed);  // agents that appear only in the future are not in an _obs file
          if (!r) continue;
          CHECK(r->roles.is_ego == a.roles.is_ego);
          CHECK(r->roles.to_predict == a.roles.to_predict);
        }
    }
  }
  const auto manifest = nlohmann::json::parse(slurp(dir.path() / "synthetic_manifest.json"));
  CHECK(manifest["seed"] == 9);
  CHECK(manifest["kinds"].size() == 5);
}

TEST_CASE("the same options write byte-identical files; a subset of kinds leaves the others unchanged") {
  testing::ScratchDir a("synthetic-a"), b("synthetic-b"), c("synthetic-c");
  DatasetOptions o;
  o.cases = 20;
  o.seed = 3;
  o.kinds = {MapKind::Roundabout, MapKind::Crosswalk};
  const auto fa = write_dataset(a.path(), o);
  write_dataset(b.path(), o);
  for (const auto& f : fa) {
    CAPTURE(f.path.string());
    CHECK(slurp(a.path() / f.path) == slurp(b.path() / f.path));
  }
  DatasetOptions single = o;
  single.kinds = {MapKind::Crosswalk};
  single.cases = 10;  // the crosswalk's share above
  write_dataset(c.path(), single);
  CHECK(slurp(c.path() / "train/SYN_Crosswalk_train.csv") == slurp(a.path() / "train/SYN_Crosswalk_train.csv"));
  CHECK(slurp(c.path() / "maps/SYN_Crosswalk.osm") == slurp(a.path() / "maps/SYN_Crosswalk.osm"));
  DatasetOptions other = o;
  other.seed = 4;
  testing::ScratchDir d("synthetic-d");
  write_dataset(d.path(), other);
  CHECK(slurp(d.path() / "train/SYN_Roundabout_train.csv") != slurp(a.path() / "train/SYN_Roundabout_train.csv"));
}

TEST_CASE("bad data set options are refused with a clear error") {
  DatasetOptions o;
  o.val_fraction = 0.8;
  o.test_fraction = 0.3;
  CHECK_THROWS_WITH_AS(split_counts(o), doctest::Contains("fractions"), Error);
  o = {};
  o.kinds.clear();
  CHECK_THROWS_WITH_AS(split_counts(o), doctest::Contains("no map kinds"), Error);
}
