#pragma once
/// \file
/// Positional encodings added to a sequence (one position per row): the fixed sinusoidal table of
/// "Attention Is All You Need" (built per call, or once as a SinusoidalTable shared by every batch) and a
/// learned table (`weight` max_len x dim, init N(0, 1) like nn.Embedding).

#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "dyngraph/autodiff/elementwise.hpp"
#include "dyngraph/autodiff/segment.hpp"
#include "dyngraph/autodiff/tile.hpp"
#include "dyngraph/nn/init.hpp"
#include "dyngraph/nn/module.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::nn {

/// positions.size() x dim table: column 2i holds sin(pos / base^(2i / dim)), column 2i + 1 the cosine of the
/// same angle. Positions may be fractional (e.g. time in seconds or steps). Throws dyngraph::Error if dim < 0.
template <class Scalar>
RowMatrix<Scalar> sinusoidal_encoding(std::span<const double> positions, Index dim, double base = 10000.0) {
  if (dim < 0) throw Error("sinusoidal_encoding: dim must be >= 0, got " + std::to_string(dim));
  std::vector<double> wavelength(static_cast<std::size_t>(dim));  // base^(2i / dim), shared by sin and cos
  for (Index j = 0; j < dim; ++j)
    wavelength[static_cast<std::size_t>(j)] = std::pow(base, double(j - j % 2) / double(dim));
  RowMatrix<Scalar> pe(static_cast<Index>(positions.size()), dim);
  for (Index i = 0; i < pe.rows(); ++i)
    for (Index j = 0; j < dim; ++j) {
      const double angle = positions[static_cast<std::size_t>(i)] / wavelength[static_cast<std::size_t>(j)];
      pe(i, j) = static_cast<Scalar>(j % 2 == 0 ? std::sin(angle) : std::cos(angle));
    }
  return pe;
}

/// The sinusoidal table of L positions (given once), added to batches of stacked sequences of length L.
/// Immutable after construction: add_to is const and may run on several tapes (threads) at once. Tapes keep
/// nothing of the table, so the object may be destroyed while a tape it was added on is still in use.
template <class Scalar>
class SinusoidalTable {
public:
  /// Builds the positions.size() x dim table of sinusoidal_encoding. Throws dyngraph::Error if dim < 0.
  SinusoidalTable(std::span<const double> positions, Index dim, double base = 10000.0)
      : table_(sinusoidal_encoding<Scalar>(positions, dim, base)) {}

  /// x: (batch * L) x dim, `batch` stacked sequences of length L -> x + the table added to each sequence
  /// (one tape node, ad::add_tiled_rows; the gradient goes to x only). Throws dyngraph::Error on other shapes.
  Var<Scalar> add_to(Tape<Scalar>& tape, Var<Scalar> x, Index batch) const {
    tape.check_var(x, "SinusoidalTable::add_to");
    if (batch < 0 || x.rows() != batch * length() || x.cols() != dim())
      throw Error("SinusoidalTable::add_to: expected " + std::to_string(batch) + " sequences of " +
                  std::to_string(length()) + " rows x " + std::to_string(dim()) + " columns, got " +
                  std::to_string(x.rows()) + "x" + std::to_string(x.cols()));
    return ad::add_tiled_rows(x, table_);
  }

  /// The L x dim table.
  const RowMatrix<Scalar>& table() const noexcept { return table_; }
  Index length() const noexcept { return table_.rows(); }
  Index dim() const noexcept { return table_.cols(); }

private:
  RowMatrix<Scalar> table_;
};

/// x + sinusoidal_encoding(positions): x is n x dim with n == positions.size(). No parameters. Builds the
/// table on every call: for repeated use keep a SinusoidalTable.
template <class Scalar>
Var<Scalar> add_sinusoidal_encoding(Tape<Scalar>& tape, Var<Scalar> x, std::span<const double> positions,
                                    double base = 10000.0) {
  tape.check_var(x, "add_sinusoidal_encoding");
  if (static_cast<Index>(positions.size()) != x.rows())
    throw Error("add_sinusoidal_encoding: " + std::to_string(positions.size()) + " positions for " +
                std::to_string(x.rows()) + " rows");
  return SinusoidalTable<Scalar>(positions, x.cols(), base).add_to(tape, x, 1);
}

/// Learned absolute positions: x + weight[positions].
template <class Scalar>
class LearnedPositionalEncoding : public Module<Scalar> {
public:
  LearnedPositionalEncoding(ParameterStore<Scalar>& store, std::string prefix, Index max_len, Index dim, Rng& rng)
      : Module<Scalar>(store, std::move(prefix)) {
    weight_ = &this->add_parameter("weight", normal_init<Scalar>(max_len, dim, 1.0, rng));
  }
  /// x: n x dim, positions: n integers in [0, max_len) -> n x dim.
  Var<Scalar> forward(Tape<Scalar>& tape, Var<Scalar> x, std::span<const Index> positions) const {
    return ad::add(x, ad::gather_rows(tape.param(*weight_), positions));
  }

private:
  Parameter<Scalar>* weight_ = nullptr;
};

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_NN_POSITIONAL_ENCODING(PREFIX, Scalar) \
  PREFIX template RowMatrix<Scalar> sinusoidal_encoding<Scalar>(std::span<const double>, Index, double); \
  PREFIX template class SinusoidalTable<Scalar>; \
  PREFIX template Var<Scalar> add_sinusoidal_encoding<Scalar>(Tape<Scalar>&, Var<Scalar>, std::span<const double>, double); \
  PREFIX template class LearnedPositionalEncoding<Scalar>;
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_NN_POSITIONAL_ENCODING)

}  // namespace dyngraph::nn
