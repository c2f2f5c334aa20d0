// predict_all / for_each_case_parallel: results in case order for any thread count, and an exception of one case
// reaches the caller (type and message intact) instead of terminating the program.
#include <doctest/doctest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "dyngraph/forecast/baselines.hpp"
#include "metrics/scenario_builders.hpp"

using namespace dyngraph;
using namespace dyngraph::forecast;
using dyngraph::testing::make_scenario;
using dyngraph::testing::straight_agent;

namespace {

std::vector<Scenario> moving_cases(int count) {
  const TimeSplit split = TimeSplit::interaction();
  std::vector<Scenario> out;
  for (int i = 0; i < count; ++i)
    out.push_back(make_scenario(std::to_string(i), {straight_agent("a", i, 0, 1 + i, 0.5, split),
                                                    straight_agent("b", 0, -i, -2, 0.25 * i, split)}));
  return out;
}

// Constant velocity, except that the cases named in `bad` throw an InputError naming the case.
class FailingPredictor final : public Predictor {
public:
  explicit FailingPredictor(std::vector<std::string> bad) : bad_(std::move(bad)) {}
  std::string name() const override { return "failing"; }
  Prediction predict(const Scenario& s) const override {
    for (const std::string& id : bad_)
      if (s.id == id) throw InputError("case " + id, InputError::Location::none(), "agents", "cannot be predicted");
    return ConstantVelocityPredictor().predict(s);
  }

private:
  std::vector<std::string> bad_;
};

}  // namespace

TEST_CASE("predict_all: case order and values do not depend on the thread count") {
  const std::vector<Scenario> cases = moving_cases(9);
  const ConstantVelocityPredictor cv;
  for (unsigned threads : {0u, 1u, 2u, 4u, 16u}) {
    const std::vector<Prediction> all = predict_all(cv, cases, threads);
    REQUIRE(all.size() == cases.size());
    for (std::size_t i = 0; i < cases.size(); ++i) {
      const Prediction one = cv.predict(cases[i]);
      CHECK(all[i].scenario_id == cases[i].id);
      CHECK(all[i].positions == one.positions);  // the same computation: bit-identical
    }
  }
  CHECK(predict_all(cv, std::span<const Scenario>{}, 4).empty());
}

TEST_CASE("predict_all: a throwing case is reported to the caller, not a terminate") {
  const std::vector<Scenario> cases = moving_cases(12);
  for (unsigned threads : {1u, 2u, 4u}) {
    CAPTURE(threads);
    const FailingPredictor model({"7"});
    CHECK_THROWS_WITH_AS(predict_all(model, cases, threads), doctest::Contains("case 7"), InputError);
  }
  // One thread runs the cases in order and stops at the first failure: the lowest failing case is reported.
  const FailingPredictor two({"3", "9"});
  CHECK_THROWS_WITH_AS(predict_all(two, cases, 1), doctest::Contains("case 3"), InputError);
  // Any exception type is carried, not only the library's.
  CHECK_THROWS_AS(for_each_case_parallel(5, 3,
                                         [](std::size_t i) {
                                           if (i == 4) throw std::runtime_error("index 4");
                                           return static_cast<int>(i);
                                         }),
                  std::runtime_error);
  const std::vector<int> squares = for_each_case_parallel(6, 3, [](std::size_t i) { return static_cast<int>(i * i); });
  CHECK(squares == std::vector<int>{0, 1, 4, 9, 16, 25});
}
