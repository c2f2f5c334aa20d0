// Malformed INTERACTION CSV input: every case must raise an InputError naming the file, the line and the field.
#include <doctest/doctest.h>

#include <string>
#include <vector>

#include <sys/stat.h>

#include "dyngraph/forecast/interaction.hpp"
#include "bad_input_corpus.hpp"

using namespace dyngraph::forecast;
using namespace dyngraph::forecast::interaction;

namespace {
const std::string kVehHeader = "track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width\n";
const std::string kChHeader = "case_id,track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width\n";
const std::string kObsHeader =
    "case_id,track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width,interesting_agent,"
    "track_to_predict\n";
const std::string kRow1 = "1,1,100,car,1,2,3,4,0,4,1.8\n";

}  // namespace

TEST_CASE("malformed track files") {
  const std::vector<dyngraph::testing::BadFile> corpus = {
      {"empty.csv", "", 1, "header", "empty file"},
      {"missing_column.csv", "track_id,frame_id,timestamp_ms,agent_type,x,y,vx\n1,1,100,car,1,2,3\n", 1, "vy",
       "missing column"},
      {"partial_box.csv", "track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad\n", 1, "length",
       "missing column"},
      {"duplicate_column.csv", "track_id,x,x\n", 1, "header", "appears twice"},
      {"non_numeric.csv", kVehHeader + kRow1 + "1,2,200,car,abc,2,3,4,0,4,1.8\n", 3, "x", "'abc' is not a number"},
      {"trailing_junk.csv", kVehHeader + "1,1,100,car,1,2m,3,4,0,4,1.8\n", 2, "y", "'2m' is not a number"},
      {"nan.csv", kVehHeader + "1,1,100,car,1,2,nan,4,0,4,1.8\n", 2, "vx", "not finite"},
      {"inf.csv", kVehHeader + "1,1,100,car,1,2,3,-inf,0,4,1.8\n", 2, "vy", "not finite"},
      {"empty_car_psi.csv", kVehHeader + "1,1,100,car,1,2,3,4,,4,1.8\n", 2, "psi_rad", "empty, expected a number"},
      {"car_without_box.csv", "track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy\n1,1,100,car,1,2,3,4\n", 2,
       "agent_type", "a car needs psi_rad"},
      {"bad_type.csv", kVehHeader + "1,1,100,truck,1,2,3,4,0,4,1.8\n", 2, "agent_type", "'truck'"},
      {"bad_frame.csv", kVehHeader + "1,1.5,100,car,1,2,3,4,0,4,1.8\n", 2, "frame_id", "is not an integer"},
      {"gap.csv", kVehHeader + kRow1 + "1,3,300,car,1,2,3,4,0,4,1.8\n", 3, "frame_id", "not contiguous"},
      {"duplicate.csv", kVehHeader + kRow1 + kRow1, 3, "frame_id", "duplicate"},
      {"reappears.csv", kVehHeader + kRow1 + "2,1,100,car,1,2,3,4,0,4,1.8\n" + "1,2,200,car,1,2,3,4,0,4,1.8\n", 4,
       "track_id", "appears again"},
      {"timestamp.csv", kVehHeader + kRow1 + "1,2,250,car,1,2,3,4,0,4,1.8\n", 3, "timestamp_ms", "expected 200"},
      {"type_change.csv", kVehHeader + kRow1 + "1,2,200,pedestrian/bicycle,1,2,3,4,,,\n", 3, "agent_type",
       "changes agent_type"},
      {"short_row.csv", kVehHeader + "1,1,100,car,1,2,3,4,0,4\n", 2, "record", "expected 11 fields"},
      {"long_row.csv", kVehHeader + kRow1 + "1,2,200,car,1,2,3,4,0,4,1.8,9\n", 3, "record", "found 12"},
      {"empty_line.csv", kVehHeader + "\n" + kRow1, 2, "record", "empty line"},
      {"unterminated_quote.csv", kVehHeader + "\"1,1,100,car,1,2,3,4,0,4,1.8\n", 2, "record", "unterminated"},
      {"stray_quote.csv", kVehHeader + "1\"x,1,100,car,1,2,3,4,0,4,1.8\n", 2, "record", "quote inside"},
      {"empty_id.csv", kVehHeader + ",1,100,car,1,2,3,4,0,4,1.8\n", 2, "track_id", "empty"},
      // The plausibility rule every reader shares (state_limits.hpp), the same as AV2 parquet's.
      {"huge_x.csv", kVehHeader + "1,1,100,car,1e308,2,3,4,0,4,1.8\n", 2, "x", "1e+308 is outside -1e7..1e7 m"},
      {"fast.csv", kVehHeader + "1,1,100,car,1,2,3000,4,0,4,1.8\n", 2, "vx", "3000 is outside -1000..1000 m/s"},
      {"heading.csv", kVehHeader + "1,1,100,car,1,2,3,4,20,4,1.8\n", 2, "psi_rad", "20 is outside -4 pi..4 pi rad"},
      {"zero_length.csv", kVehHeader + "1,1,100,car,1,2,3,4,0,0,1.8\n", 2, "length", "0 is not a box size in (0, 100] m"},
      {"negative_width.csv", kVehHeader + "1,1,100,car,1,2,3,4,0,4,-1.8\n", 2, "width", "-1.8 is not a box size"},
      {"pedestrian_box.csv", kVehHeader + "P1,1,100,pedestrian/bicycle,1,2,3,4,,-1,\n", 2, "length",
       "-1 is not a box size"},
  };
  dyngraph::testing::check_bad_files(corpus, [](const std::filesystem::path& p) { read_track_file(p); });
}

TEST_CASE("malformed challenge CSVs") {
  const std::vector<dyngraph::testing::BadFile> corpus = {
      {"X_train.csv", "track_id,frame_id\n", 1, "case_id", "missing column"},
      {"no_psi_train.csv", "case_id,track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy\n", 1, "psi_rad",
       "missing column"},
      {"frame_train.csv", kChHeader + "1,1,41,4100,car,1,2,3,4,0,4,1.8\n", 2, "frame_id", "outside 1..40"},
      {"frame_obs.csv", kObsHeader + "1,1,11,1100,car,1,2,3,4,0,4,1.8,1,1\n", 2, "frame_id", "outside 1..10"},
      {"dup_train.csv", kChHeader + "1,1,1,100,car,1,2,3,4,0,4,1.8\n2,1,1,100,car,1,2,3,4,0,4,1.8\n" +
                            "1,1,1,100,car,1,2,3,4,0,4,1.8\n",
       4, "frame_id", "duplicate (case_id, track_id, frame_id) = (1, 1, 1)"},
      {"clock_train.csv", kChHeader + "1,1,1,100,car,1,2,3,4,0,4,1.8\n1,2,5,600,car,1,2,3,4,0,4,1.8\n", 3,
       "timestamp_ms", "expected 500"},
      {"nan_train.csv", kChHeader + "1,1,1,100,car,1,NaN,3,4,0,4,1.8\n", 2, "y", "not finite"},
      {"empty_case_train.csv", kChHeader + ",1,1,100,car,1,2,3,4,0,4,1.8\n", 2, "case_id", "empty"},
      {"flag_obs.csv", kObsHeader + "1,1,1,100,car,1,2,3,4,0,4,1.8,2,1\n", 2, "interesting_agent", "expected 0 or 1"},
      {"flag_change_obs.csv", kObsHeader + "1,1,1,100,car,1,2,3,4,0,4,1.8,1,1\n1,1,2,200,car,1,2,3,4,0,4,1.8,1,0\n",
       3, "track_to_predict", "changes within track"},
      {"two_egos_obs.csv", kObsHeader + "1,1,1,100,car,1,2,3,4,0,4,1.8,1,1\n1,2,1,100,car,1,2,3,4,0,4,1.8,1,1\n", 3,
       "interesting_agent", "second interesting agent"},
      {"no_ego_obs.csv", kObsHeader + "1,1,1,100,car,1,2,3,4,0,4,1.8,1,1\n2,1,1,100,car,1,2,3,4,0,4,1.8,0,1\n", 3,
       "interesting_agent", "case 2 has no interesting agent"},
      {"half_roles_obs.csv", "case_id,track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width,"
                             "interesting_agent\n",
       1, "track_to_predict", "missing column"},
  };
  dyngraph::testing::check_bad_files(corpus, [](const std::filesystem::path& p) { read_challenge_csv(p); });
}

TEST_CASE("a file that does not exist is a dyngraph::Error naming the path") {
  CHECK_THROWS_WITH_AS(read_track_file("no/such/vehicle_tracks_000.csv"),
                       doctest::Contains("no/such/vehicle_tracks_000.csv"), dyngraph::Error);
}

TEST_CASE("a FIFO or a directory is refused at once instead of blocking or reading garbage") {
  dyngraph::testing::ScratchDir dir("interaction-fifo");
  const auto fifo = dir.path() / "vehicle_tracks_000.csv";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);  // nobody writes to it: opening it for reading would block forever
  const std::string fifo_error = fifo.string() + ": file: not a regular file (a directory, FIFO, socket or device); expected a file";
  CHECK_THROWS_WITH_AS(read_track_file(fifo), fifo_error.c_str(), dyngraph::InputError);
  CHECK_THROWS_WITH_AS(read_challenge_csv(dir.path()), doctest::Contains("not a regular file"), dyngraph::InputError);
}
