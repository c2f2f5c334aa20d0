// progd generate + progd inspect, run as processes: the counts written are the counts asked for, and inspect
// reports them back; bad options fail with a usage message.
#include <doctest/doctest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/wait.h>

#include "test_support.hpp"

namespace {

struct Result {
  int status = -1;
  std::string output;  // stdout and stderr
};

Result progd(const std::string& args) {
  Result r;
  const std::string cmd = std::string("'") + dyngraph::testing::progd_executable() + "' " + args + " 2>&1";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  REQUIRE(pipe != nullptr);
  std::array<char, 4096> buf{};
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int raw = ::pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

}  // namespace

TEST_CASE("progd generate writes the cases asked for and progd inspect counts them back") {
  dyngraph::testing::ScratchDir dir("synthetic-cli");
  const std::string out = dir.path().string();
  const Result gen = progd("generate --out '" + out + "' --cases 37 --seed 5 --kinds intersection,crosswalk "
                           "--split-val 0.3 --split-test 0.1");
  INFO(gen.output);
  REQUIRE(gen.status == 0);
  CHECK(contains(gen.output, "generated 37 cases of 2 map kind(s)"));
  // 37 = 19 + 18. Intersection: val round(5.7) = 6, test round(1.9) = 2, train 11. Crosswalk: 5, 2, 11.
  CHECK(contains(gen.output, "SYN_Intersection_train.csv (11 cases)"));
  CHECK(contains(gen.output, "SYN_Intersection_val.csv (6 cases)"));
  CHECK(contains(gen.output, "SYN_Intersection_obs.csv (2 cases)"));
  CHECK(contains(gen.output, "SYN_Crosswalk_train.csv (11 cases)"));
  CHECK(contains(gen.output, "SYN_Crosswalk_val.csv (5 cases)"));
  CHECK(contains(gen.output, "SYN_Crosswalk_obs.csv (2 cases)"));
  CHECK(std::filesystem::exists(dir.path() / "maps" / "SYN_Intersection.osm"));
  CHECK_FALSE(std::filesystem::exists(dir.path() / "maps" / "SYN_Roundabout.osm"));

  const Result all = progd("inspect '" + out + "'");
  INFO(all.output);
  REQUIRE(all.status == 0);
  // 2 maps + 6 CSVs + the manifest; 20 + 4 lanes.
  CHECK(contains(all.output, "total: 9 files, 2 maps (24 lanes), 37 cases"));
  CHECK(contains(all.output, "train/SYN_Intersection_train.csv: INTERACTION challenge CSV (train/val)\n  11 cases"));
  CHECK(contains(all.output, "val/SYN_Crosswalk_val.csv: INTERACTION challenge CSV (train/val)\n  5 cases"));
  CHECK(contains(all.output, "test_multi-agent/SYN_Crosswalk_obs.csv: INTERACTION challenge CSV (test, observed only)\n  2 cases"));
  CHECK(contains(all.output, "egos 2"));  // one interesting agent per test case
  CHECK(contains(all.output, "steps per case: 40 at 10 Hz (10 observed + 30 future)"));

  // A file that is not a challenge CSV is reported with the reader's error and skipped; the rest still counts.
  {
    std::ofstream bad(dir.path() / "notes.csv");
    bad << "a,b\n1,2\n";
  }
  const Result mixed = progd("inspect '" + out + "'");
  INFO(mixed.output);
  CHECK(mixed.status == 0);
  CHECK(contains(mixed.output, "notes.csv: cannot read: "));
  CHECK(contains(mixed.output, "missing column"));
  CHECK(contains(mixed.output, "unreadable: 1 files"));
  CHECK(contains(mixed.output, "total: 9 files, 2 maps (24 lanes), 37 cases"));

  // Every reader's failure is skipped the same way, whatever library raised it underneath (pugixml, the parquet
  // reader, nlohmann's number range): each bad file is named and the directory listing goes on.
  {
    std::ofstream(dir.path() / "broken.osm") << "<osm version=\"0.6\"><node id=\"1\" lat=";
    std::ofstream(dir.path() / "scenario_broken.parquet") << "PAR1 not a parquet file PAR1";
    std::ofstream(dir.path() / "log_map_archive_broken.json") << R"({"lane_segments": {"1": {"id": 1e309}}})";
  }
  const Result hostile = progd("inspect '" + out + "'");
  INFO(hostile.output);
  CHECK(hostile.status == 0);
  CHECK(contains(hostile.output, "broken.osm: cannot read: "));
  CHECK(contains(hostile.output, "scenario_broken.parquet: cannot read: "));
  CHECK(contains(hostile.output, "log_map_archive_broken.json: cannot read: "));
  CHECK(contains(hostile.output, "unreadable: 4 files"));
  CHECK(contains(hostile.output, "total: 9 files, 2 maps (24 lanes), 37 cases"));

  const Result map = progd("inspect --path '" + out + "/maps/SYN_Crosswalk.osm'");
  INFO(map.output);
  CHECK(map.status == 0);
  CHECK(contains(map.output, "map SYN_Crosswalk: 4 lanes (vehicle 4), 2 crosswalks"));
  CHECK(contains(map.output, "lane length: total 480.0 m"));  // 2 directions x 240 m
}

TEST_CASE("progd generate and inspect: --help, and usage errors that name the option") {
  const Result help = progd("generate --help");
  CHECK(help.status == 0);
  CHECK(contains(help.output, "usage: progd generate --out DIR --cases N --seed S"));
  CHECK(contains(help.output, "--split-val"));
  CHECK(progd("inspect --help").status == 0);

  const Result zero = progd("generate --out /nonexistent-dir-never-written --cases 0 --seed 1");
  CHECK(zero.status == 2);
  CHECK(contains(zero.output, "--cases"));
  const Result kind = progd("generate --out /nonexistent-dir-never-written --cases 5 --seed 1 --kinds highway");
  CHECK(kind.status == 2);
  CHECK(contains(kind.output, "unknown kind 'highway'"));
  const Result seed = progd("generate --out /nonexistent-dir-never-written --cases 5 --seed -3");
  CHECK(seed.status == 2);
  CHECK(contains(seed.output, "--seed"));
  const Result missing = progd("inspect /nonexistent-path-for-inspect");
  CHECK(missing.status == 2);
  CHECK(contains(missing.output, "no such file or directory"));
}
