// progd predict -> metrics -> plot end to end on submission/data/TestMerge_val.csv: two cases, cars at constant
// velocity except car 2 of case 2, which accelerates at 1 m/s^2 from 5 m/s (so constant velocity is off by
// 0.005 j^2 m at future step j), a pedestrian, and car 4 of case 2, seen only in frames 1..20 (predicted, but not
// a target: no ground truth at the end).
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>
#include <pugixml.hpp>

#include <fstream>
#include <string>

#include "progd_runner.hpp"
#include "test_support.hpp"

namespace {

using progd_test::progd;
using progd_test::read_json;
using progd_test::Run;

const std::string kData = (dyngraph::testing::test_source_dir() / "submission" / "data" / "TestMerge_val.csv").string();

// Hand-computed: case 1 scores 0; case 2 has targets car 1 (exact) and car 2 (errors 0.005 j^2, j = 1..30).
constexpr double kCase2Ade = 0.005 * 9455.0 / 60.0;  // sum j^2 = 9455 over 2 agents x 30 steps
constexpr double kCase2Fde = 4.5 / 2.0;              // 0.005 * 900 = 4.5 m for car 2, 0 for car 1

}  // namespace

TEST_CASE("progd predict -> metrics reproduces the hand-computed constant-velocity scores") {
  dyngraph::testing::ScratchDir dir("progd-cli");
  const auto out = dir.path() / "cv";
  Run r = progd("predict --model cv --data \"" + kData + "\" --out \"" + out.string() + "\"", dir.path() / "log1");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  REQUIRE(std::filesystem::exists(out / "TestMerge_sub.csv"));

  for (const std::string variant : {"official", "fjmp"}) {
    const auto json = dir.path() / (variant + ".json");
    r = progd("metrics --format interaction --gt \"" + kData + "\" --pred \"" + out.string() + "\" --variant " + variant +
                  " --json \"" + json.string() + "\"",
              dir.path() / "log2");
    REQUIRE_MESSAGE(r.status == 0, r.output);
    CHECK(r.output.find("minJointFDE             1.125000") != std::string::npos);
    const nlohmann::json j = read_json(json);
    const auto& s = j["summary"];
    CHECK(s["variant"] == variant);
    CHECK(s["num_cases"] == 2);
    CHECK(s["num_agents"] == 5);  // case 1: 3 cars; case 2: cars 1 and 2 (car 4 has no ground truth at the end)
    CHECK(s["minJointADE"].get<double>() == doctest::Approx(kCase2Ade / 2));
    CHECK(s["minJointFDE"].get<double>() == doctest::Approx(kCase2Fde / 2));
    CHECK(s["minJointMR"].get<double>() == doctest::Approx(0.25));  // car 2 misses longitudinally (4.5 > 1.78 m)
    CHECK(s["CrossCollisionRate"].get<double>() == 0.0);
    CHECK(s["ConsistentMinJointMR"].get<double>() == doctest::Approx(0.25));
    const auto& c1 = j["cases"][0];
    CHECK(c1["case_id"] == "1");
    CHECK(c1["minJointADE"].get<double>() < 1e-12);
    CHECK(c1["minJointFDE"].get<double>() < 1e-12);
    CHECK(j["cases"][1]["num_agents"] == 2);
    CHECK(j["cases"][1]["minJointFDE"].get<double>() == doctest::Approx(kCase2Fde));
  }
}

TEST_CASE("the kinematic baseline writes 6 modes and scores no worse than constant velocity") {
  dyngraph::testing::ScratchDir dir("progd-cli-kin");
  Run r = progd("predict --model kinematic --data \"" + kData + "\" --out \"" + dir.path().string() + "\"", dir.path() / "log");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  std::ifstream sub(dir.path() / "TestMerge_sub.csv");
  std::string header;
  std::getline(sub, header);
  CHECK(header.find(",x6,y6,psi_rad6") != std::string::npos);
  const auto json = dir.path() / "m.json";
  r = progd("metrics --format interaction --gt \"" + kData + "\" --pred \"" + dir.path().string() + "\" --json \"" +
                json.string() + "\"",
            dir.path() / "log2");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  const nlohmann::json j = read_json(json);
  CHECK(j["summary"]["minJointFDE"].get<double>() <= kCase2Fde / 2 + 1e-9);
  CHECK(j["cases"][0]["mode_fde"].size() == 6);

  // progd plot: one dashed path and one 'x' per mode and predicted agent (cars 1, 2 and 4 of case 2).
  const auto svg = dir.path() / "fig.svg";
  r = progd("plot --data \"" + kData + "\" --case 2 --pred \"" + (dir.path() / "TestMerge_sub.csv").string() +
                "\" --modes 3 --out \"" + svg.string() + "\"",
            dir.path() / "log3");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  pugi::xml_document doc;
  REQUIRE(doc.load_file(svg.c_str()));
  CHECK(doc.select_nodes("//path[contains(@class, 'prediction')]").size() == 9);
  CHECK(doc.select_nodes("//path[contains(@class, 'endpoint')]").size() == 9);
  CHECK(doc.select_nodes("//path[@class='agent-box']").size() == 4);
}

TEST_CASE("progd metrics fails with a clear message on a missing case and on bad options") {
  dyngraph::testing::ScratchDir dir("progd-cli-err");
  std::ifstream in(kData);
  std::string line, only_case_1;
  while (std::getline(in, line))
    if (line.rfind("2,", 0) != 0) only_case_1 += line + "\n";
  { std::ofstream(dir.path() / "TestMerge_val.csv") << only_case_1; }
  Run r = progd("predict --model cv --data \"" + (dir.path() / "TestMerge_val.csv").string() + "\" --out \"" +
                    (dir.path() / "p").string() + "\"",
                dir.path() / "log");
  REQUIRE(r.status == 0);
  r = progd("metrics --format interaction --gt \"" + kData + "\" --pred \"" + (dir.path() / "p").string() + "\"",
            dir.path() / "log2");
  CHECK(r.status != 0);
  CHECK(r.output.find("no prediction for ground-truth case 2 of TestMerge") != std::string::npos);
  r = progd("metrics --format nope --gt a --pred b", dir.path() / "log3");
  CHECK(r.status == 2);
  CHECK(r.output.find("--format: unknown value 'nope', expected one of interaction|av2") != std::string::npos);
  r = progd("predict --model lstm --data a --out b", dir.path() / "log4");
  CHECK(r.status == 2);
  CHECK(r.output.find("unknown --model 'lstm'") != std::string::npos);
}

TEST_CASE("progd predict -> metrics on the real AV2 scenario") {
  const std::filesystem::path av2 = dyngraph::testing::data_dir() / "av2" / "forecasting_scenarios";
  dyngraph::testing::ScratchDir dir("progd-cli-av2");
  nlohmann::json result[2];
  const char* models[2] = {"cv", "kinematic"};
  for (int m = 0; m < 2; ++m) {
    const auto out = dir.path() / models[m];
    Run r = progd("predict --format av2 --model " + std::string(models[m]) + " --data \"" + av2.string() + "\" --out \"" +
                      out.string() + "\"",
                  dir.path() / "log");
    REQUIRE_MESSAGE(r.status == 0, r.output);
    r = progd("metrics --format av2 --gt \"" + av2.string() + "\" --pred \"" + (out / "av2_predictions.json").string() +
                  "\" --json \"" + (out / "m.json").string() + "\"",
              dir.path() / "log2");
    REQUIRE_MESSAGE(r.status == 0, r.output);
    result[m] = read_json(out / "m.json");
  }
  const auto& cv = result[0]["summary"];
  const auto& kin = result[1]["summary"];
  CHECK(cv["num_scored"] == 2);  // the focal and the scored track
  // One CV world: K = 1 and K agree, and Brier adds nothing (p = 1).
  CHECK(cv["minJFDE"].get<double>() == cv["minJFDE_k1"].get<double>());
  CHECK(cv["brier_minJFDE"].get<double>() == doctest::Approx(cv["minJFDE"].get<double>()));
  // The kinematic top world is mode 0 (constant velocity along the heading): K = 1 matches CV to the
  // integration error; 6 worlds cannot do worse; Brier adds (1 - p_best)^2 with p <= 0.3.
  CHECK(kin["minJFDE_k1"].get<double>() == doctest::Approx(cv["minJFDE"].get<double>()).epsilon(1e-6));
  CHECK(kin["minJFDE"].get<double>() <= kin["minJFDE_k1"].get<double>());
  CHECK(kin["brier_minJFDE"].get<double>() >= kin["minJFDE"].get<double>() + 0.49 - 1e-12);
  CHECK(result[1]["cases"][0]["world_fde"].size() == 6);
}

TEST_CASE("progd predict --model progd writes submissions that metrics accepts") {
  dyngraph::testing::ScratchDir dir("progd-cli-model");
  const auto out = dir.path() / "progd";
  Run r = progd("predict --model progd --config small --data \"" + kData + "\" --out \"" + out.string() + "\"",
                dir.path() / "log1");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  CHECK(r.output.find("untrained") != std::string::npos);
  REQUIRE(std::filesystem::exists(out / "TestMerge_sub.csv"));
  r = progd("metrics --format interaction --gt \"" + kData + "\" --pred \"" + out.string() + "\"", dir.path() / "log2");
  REQUIRE_MESSAGE(r.status == 0, r.output);
  CHECK(r.output.find("minJointFDE") != std::string::npos);
  r = progd("predict --model progd --config nonsense --data \"" + kData + "\" --out \"" + out.string() + "\"",
            dir.path() / "log3");
  CHECK(r.status != 0);
  CHECK(r.output.find("unknown ProgD preset 'nonsense'") != std::string::npos);
}
