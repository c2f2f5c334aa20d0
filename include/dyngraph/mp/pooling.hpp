#pragma once
/// \file
/// Graph pooling and unpooling: reduce node rows into groups (e.g. lane segments into their polylines) and
/// broadcast group rows back to their members.
///
///     pool_rows(x, group, G, Pool::Max)   x: N x F, group: N entries in [0, G) -> G x F (0 for an empty group)
///     unpool_rows(p, group)               p: G x F -> N x F, row i = p(group[i])
///
/// Both are differentiable (max sends the gradient to the first member attaining the maximum; mean divides
/// by the member count) and accumulate (+=) into their input's gradient. `group` is copied.

#include <span>

#include "dyngraph/autodiff/segment.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::mp {

enum class Pool { Max, Mean };

/// Segment max or mean of the rows of x into num_groups groups: N x F -> num_groups x F.
template <class Scalar>
ad::Var<Scalar> pool_rows(ad::Var<Scalar> x, std::span<const Index> group, Index num_groups, Pool how) {
  return how == Pool::Max ? ad::scatter_max_rows(x, group, num_groups) : ad::scatter_mean_rows(x, group, num_groups);
}

/// Copies each group's row back to its members: num_groups x F -> group.size() x F.
template <class Scalar>
ad::Var<Scalar> unpool_rows(ad::Var<Scalar> pooled, std::span<const Index> group) {
  return ad::gather_rows(pooled, group);
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_MP_POOLING(PREFIX, Scalar) \
  PREFIX template ad::Var<Scalar> pool_rows<Scalar>(ad::Var<Scalar>, std::span<const Index>, Index, Pool); \
  PREFIX template ad::Var<Scalar> unpool_rows<Scalar>(ad::Var<Scalar>, std::span<const Index>);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_MP_POOLING)

}  // namespace dyngraph::mp
