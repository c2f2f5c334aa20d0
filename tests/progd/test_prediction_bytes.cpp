#include <doctest/doctest.h>

#include <string>
#include <vector>

#include "progd/prediction_bytes.hpp"

namespace fc = dyngraph::forecast;

TEST_CASE("prediction bytes: forecasts round-trip exactly, in order; truncated bytes are an error") {
  fc::Prediction a = fc::Prediction::zeros("case-7", {2, 0}, 3, 4);
  for (dyngraph::Index i = 0; i < a.positions.size(); ++i) a.positions.data()[i] = 0.1 * static_cast<double>(i) - 1.0 / 3.0;
  a.probabilities << 0.5, 0.25, 0.25;
  fc::Prediction b = fc::Prediction::zeros("", {5}, 1, 2);
  b.yaw = Eigen::VectorXd::LinSpaced(2, -3.0, 3.0);  // with yaw
  std::string bytes;
  progd::append_prediction_bytes({a}, bytes);
  progd::append_prediction_bytes({b}, bytes);
  std::vector<fc::Prediction> back;
  progd::read_prediction_bytes(bytes, back);
  REQUIRE(back.size() == 2);
  for (std::size_t k = 0; k < 2; ++k) {
    const fc::Prediction& want = k == 0 ? a : b;
    const fc::Prediction& got = back[k];
    CHECK(got.scenario_id == want.scenario_id);
    CHECK(got.agents == want.agents);
    CHECK(got.num_modes == want.num_modes);
    CHECK(got.num_steps == want.num_steps);
    CHECK(got.positions == want.positions);  // exact, no text round trip
    CHECK(got.yaw.size() == want.yaw.size());
    CHECK(got.yaw == want.yaw);
    CHECK(got.probabilities == want.probabilities);
  }
  std::vector<fc::Prediction> none;
  progd::read_prediction_bytes("", none);
  CHECK(none.empty());
  CHECK_THROWS_WITH_AS(progd::read_prediction_bytes(bytes.substr(0, bytes.size() - 3), none),
                       doctest::Contains("end inside a prediction"), dyngraph::Error);
}
