#pragma once
/// \file
/// What a training loss callback (train/fit.hpp) receives and returns, and the error a non-finite loss raises.
///
///     train::Loss<float> loss_of(ad::Tape<float>& tape, const train::Sample& s);  // s.index: data set row
///
/// `total` is the 1 x 1 value that is differentiated; `terms` are its named parts (or any other 1 x 1 values
/// worth watching), logged as batch means and checked by the NaN/Inf guard together with the total.
/// Backward runs after the callback returns: matrices the tape refers to (tape.constant_ref, inputs built per
/// sample) must outlive the call; keep them in storage indexed by Sample::slot (one entry per batch position).

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph::train {

/// One sample of a batch as the loss callback sees it.
struct Sample {
  Index index = 0;         ///< row of the data set, 0 .. num_samples - 1
  Index slot = 0;          ///< position in the batch, 0 .. batch_size - 1 (distinct within a step)
  std::uint64_t seed = 0;  ///< for dropout or augmentation: a function of (run seed, step, slot in the batch),
                           ///< so a resumed run draws the same numbers
};

/// The loss of one sample: the differentiated total and its named parts (all 1 x 1, on the callback's tape).
/// Every sample of a run must report the same term names in the same order.
template <class Scalar>
struct Loss {
  ad::Var<Scalar> total;
  std::vector<std::pair<std::string, ad::Var<Scalar>>> terms;
};

/// A loss term (or the gradient norm) was NaN or infinite: the step was not applied, nothing was saved.
class NonFiniteLossError : public Error {
public:
  NonFiniteLossError(std::int64_t step, std::string term, const std::string& detail)
      : Error("training step " + std::to_string(step) + ": loss term '" + term + "' is not finite (" + detail +
              "); the step was not applied and the last checkpoint is unchanged"),
        step_(step),
        term_(std::move(term)) {}
  std::int64_t step() const noexcept { return step_; }  ///< 1-based number of the step that failed
  const std::string& term() const noexcept { return term_; }

private:
  std::int64_t step_;
  std::string term_;
};

}  // namespace dyngraph::train
