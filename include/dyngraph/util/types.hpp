#pragma once
/// \file
/// Index, id and matrix aliases used across dyngraph.

#include <cstdint>

#include <Eigen/Core>

namespace dyngraph {

/// Position of a node or edge inside one store (0-based, dense). Signed, like Eigen::Index.
using Index = std::int64_t;
/// Stable identity of a node across snapshots (an agent keeps its NodeId when others come and go).
using NodeId = std::int64_t;

/// Row-major dynamic matrix: one row per node or edge, so gathers and scatters touch contiguous rows.
template <class Scalar>
using RowMatrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// 2-D coordinates in metres, one row (x, y) per node. Always double: geometry must not lose centimetres
/// at map-frame magnitudes, whatever Scalar the features use.
using Coordinates = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;

}  // namespace dyngraph
