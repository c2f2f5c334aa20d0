#pragma once
/// \file
/// Progressive decoding over snapshots, for any schema (ProgD's decoder loop, paper Sec. 3.3). The future is
/// split into P snapshots of tau steps; snapshot p (0-based) covers steps [tau p + 1, tau (p + 1)]. With c_p the
/// coordinates of the Moving nodes at t = tau p (c_0 = `initial`) and x_0 = `initial_features`, for every p:
///
///     G_p     = construct(p, c_p)                                   the graph from the decoded state
///     coarse  = coarse(p, G_p, enter(p, x_p), c_p)                  a layer + head on G_p
///     G'_p    = update(p, G_p, coarse.coordinates)                  the graph from the coarse prediction
///     refined = refine(p, G'_p, between(p, coarse), c_p)            another layer + head on G'_p
///     c_{p+1} = refined.coordinates,  x_{p+1} = refined.features
///
/// The loop knows nothing about the model: the stages are caller functions (layers, heads, edge builders), and
/// the coordinates are plain values (the graph structure is discrete, gradients flow through the features and
/// outputs only). ProgressiveGraphs::static_first is the ablation with G_0 for every G_p and G'_p. Without a
/// coarse stage the loop is single-scale: refined = refine(p, G_p, enter(p, x_p), c_p), no G'_p.
///
/// Lifetimes: with record = true every graph a step saw is kept, at the same address, in the result's
/// snapshots, so a step may leave tape nodes that read graph storage in place (input_features) while the result
/// lives unmodified. With record = false each graph dies with its iteration: steps must copy what the tape
/// needs (HeteroConv does). Thread safety: one call uses one tape; calls on different tapes may run at once
/// if the stage functions allow it.

#include <array>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/core/snapshot_sequence.hpp"
#include "dyngraph/mp/node_features.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph::mp {

/// Which graphs the steps of snapshot p see.
enum class ProgressiveGraphs {
  rebuilt,       ///< G_p from c_p and G'_p from the coarse coordinates (the paper)
  static_first,  ///< G_0, built once from `initial`, as every G_p and G'_p (update is never called)
};

/// What one coarse or refine step produced.
template <SchemaType Schema, class Scalar>
struct StepResult {
  NodeFeatures<Schema, Scalar> features;  ///< node features after the step's layer
  ad::Var<Scalar> output;                 ///< what the head predicted (layout chosen by the caller)
  Coordinates coordinates;                ///< the Moving nodes' coordinates after the step, N x 2 metres
};

/// The caller's pieces of the loop. construct and refine are required; coarse is optional (empty: one step per
/// snapshot, on G_p); the others default as noted.
template <SchemaType Schema, class Moving, class Scalar = float>
struct ProgressiveStages {
  static_assert(Schema::template has_node_type<Moving>, "ProgressiveStages: Moving must be a node type of the schema");
  using Graph = HeteroGraph<Schema, Scalar>;
  using Features = NodeFeatures<Schema, Scalar>;
  using Result = StepResult<Schema, Scalar>;
  /// A step on graph g with input features x; `start` is c_p, the Moving coordinates at the start of the
  /// interval (heads usually predict offsets from it). Returns coordinates for every Moving node of g.
  using Step = std::function<Result(ad::Tape<Scalar>&, Index p, const Graph& g, const Features& x,
                                    const Coordinates& start)>;

  /// G_p from the Moving nodes' coordinates (N x 2 metres). Must have N Moving nodes.
  std::function<Graph(Index p, const Coordinates& coords)> construct;
  /// G'_p from G_p and the coarse coordinates (N x 2 metres). Empty: construct(p, coords).
  std::function<Graph(Index p, const Graph& g_p, const Coordinates& coords)> update;
  Step coarse, refine;
  /// The features entering snapshot p's coarse step from x_p (initial_features or the previous refined
  /// features). Empty: x_p unchanged.
  std::function<Features(ad::Tape<Scalar>&, Index p, const Features& previous)> enter;
  /// The features entering snapshot p's refine step from its coarse step. Empty: coarse.features.
  std::function<Features(ad::Tape<Scalar>&, Index p, const Result& coarse)> between;
  ProgressiveGraphs graphs = ProgressiveGraphs::rebuilt;
};

/// Everything the loop produced. coarse[p] and refined[p] are snapshot p's steps (P each; coarse is empty
/// without a coarse stage). When recorded, snapshots holds 2P graphs: position 2p is G_p and 2p + 1 is G'_p,
/// both with interval [tau p + 1, tau (p + 1)] and index() = position (P graphs, G_p only, without a coarse
/// stage); empty when not recorded.
template <SchemaType Schema, class Scalar>
struct ProgressiveResult {
  std::vector<StepResult<Schema, Scalar>> coarse, refined;
  SnapshotSequence<Schema, Scalar> snapshots;
};

/// The paper's name of position k of a recorded sequence (1-based p): "G1", "G'1", "G2", "G'2", ...
inline std::string progressive_snapshot_name(Index position) {
  return (position % 2 == 0 ? "G" : "G'") + std::to_string(position / 2 + 1);
}

namespace detail {

// Where the loop keeps its graphs: in the future result's snapshots when recording (reserved up front, so a
// kept graph never moves), else in two slots (G_p, G'_p) that the next iteration overwrites.
template <SchemaType Schema, class Scalar>
class ProgressiveGraphKeeper {
public:
  using Graph = HeteroGraph<Schema, Scalar>;

  ProgressiveGraphKeeper(bool record, Index num_snapshots) : record_(record) {
    if (record_) kept_.reserve(static_cast<std::size_t>(2 * num_snapshots));
  }
  /// Keeps `g` as the graph of `slot` (0: G_p, 1: G'_p) covering `interval`; returns the kept graph.
  const Graph& keep(Graph g, int slot, TimeInterval interval) {
    if (!record_) return slots_[static_cast<std::size_t>(slot)] = std::move(g);
    kept_.emplace_back(std::move(g), static_cast<Index>(kept_.size()), interval);
    return kept_.back().graph();
  }
  /// Uses an already kept graph again: records a copy covering `interval` (when recording); returns `g`.
  const Graph& reuse(const Graph& g, TimeInterval interval) {
    if (record_) kept_.emplace_back(g, static_cast<Index>(kept_.size()), interval);
    return g;
  }
  SnapshotSequence<Schema, Scalar> take() { return SnapshotSequence<Schema, Scalar>(std::move(kept_)); }

private:
  bool record_;
  std::vector<Snapshot<Schema, Scalar>> kept_;
  std::array<Graph, 2> slots_{};
};

// `g` (what `stage` gave for snapshot p), unless its Moving count differs from n: then an Error naming p.
template <class Moving, class Graph>
Graph checked_graph(const char* stage, Index p, Graph g, Index n) {
  const Index got = g.template num_nodes<Moving>();
  if (got != n)
    throw Error("run_progressive: snapshot p = " + std::to_string(p) + ": " + stage + " gave a graph with " +
                std::to_string(got) + " '" + std::string(Moving::name) + "' nodes; expected " + std::to_string(n) +
                ", one per coordinate row");
  return g;
}

// `r` (what `stage` of snapshot p returned), unless it has no coordinate row per Moving node: then an Error.
template <class Moving, class Result>
Result checked_step(const char* stage, Index p, Result r, Index n) {
  if (r.coordinates.rows() != n)
    throw Error("run_progressive: snapshot p = " + std::to_string(p) + ": " + stage + " gave " +
                std::to_string(r.coordinates.rows()) + " coordinate rows; expected " + std::to_string(n) +
                ", one per '" + std::string(Moving::name) + "' node");
  return r;
}

}  // namespace detail

/// Runs the loop of the file comment for num_snapshots = P >= 0 snapshots of steps_per_snapshot = tau >= 1
/// steps, from `initial` (N x 2 metres, the Moving nodes at t = 0) and `initial_features` (x_0). Calls, per
/// p: construct, enter, coarse, update, between, refine, in this order (static_first: construct only for
/// p = 0, update never). Records the 2P graphs when `record` (see ProgressiveResult and the lifetimes in the
/// file comment). Throws dyngraph::Error naming p if construct or update returns a graph whose Moving count
/// differs from N, or a step returns coordinates that are not N x 2; also on a missing required stage or a bad
/// P or tau. Exceptions from the stages pass through.
template <SchemaType Schema, class Moving, class Scalar>
ProgressiveResult<Schema, Scalar> run_progressive(ad::Tape<Scalar>& tape,
                                                  const ProgressiveStages<Schema, Moving, Scalar>& stages,
                                                  Index num_snapshots, Index steps_per_snapshot,
                                                  const Coordinates& initial,
                                                  const NodeFeatures<Schema, Scalar>& initial_features,
                                                  bool record = true) {
  using Graph = HeteroGraph<Schema, Scalar>;
  if (!stages.construct || !stages.refine)
    throw Error("run_progressive: the stages construct and refine are required");
  if (num_snapshots < 0 || steps_per_snapshot < 1)
    throw Error("run_progressive: num_snapshots = " + std::to_string(num_snapshots) + ", steps_per_snapshot = " +
                std::to_string(steps_per_snapshot) + "; expected num_snapshots >= 0 and steps_per_snapshot >= 1");
  const Index n = initial.rows();
  const auto construct = [&](Index p, const Coordinates& c) {
    return detail::checked_graph<Moving>("construct", p, stages.construct(p, c), n);
  };
  const auto update = [&](Index p, const Graph& g_p, const Coordinates& c) {
    return detail::checked_graph<Moving>("update", p, stages.update ? stages.update(p, g_p, c) : stages.construct(p, c),
                                         n);
  };
  using Step = typename ProgressiveStages<Schema, Moving, Scalar>::Step;
  const auto step = [&](const char* name, const Step& f, Index p, const Graph& g, const NodeFeatures<Schema, Scalar>& x,
                        const Coordinates& start) {
    return detail::checked_step<Moving>(name, p, f(tape, p, g, x, start), n);
  };
  const bool rebuild = stages.graphs == ProgressiveGraphs::rebuilt;
  detail::ProgressiveGraphKeeper<Schema, Scalar> graphs(record, num_snapshots);
  const Graph* first = nullptr;  // G_0, for static_first

  ProgressiveResult<Schema, Scalar> result;
  Coordinates start = initial;
  NodeFeatures<Schema, Scalar> previous = initial_features;
  for (Index p = 0; p < num_snapshots; ++p) {
    const TimeInterval interval{steps_per_snapshot * p + 1, steps_per_snapshot * (p + 1)};
    // Construct G_p from the state decoded so far (static_first: G_0 again).
    const Graph& g = rebuild || p == 0 ? graphs.keep(construct(p, start), 0, interval) : graphs.reuse(*first, interval);
    if (p == 0) first = &g;
    const auto x = stages.enter ? stages.enter(tape, p, previous) : previous;
    if (!stages.coarse) {  // single scale: refine on G_p
      result.refined.push_back(step("the refine step", stages.refine, p, g, x, start));
    } else {
      // Coarse prediction on G_p.
      auto coarse = step("the coarse step", stages.coarse, p, g, x, start);
      // Snapshot update: G'_p from the coarse coordinates.
      const Graph& g_updated =
          rebuild ? graphs.keep(update(p, g, coarse.coordinates), 1, interval) : graphs.reuse(*first, interval);
      // Refinement on G'_p.
      const auto x_refine = stages.between ? stages.between(tape, p, coarse) : coarse.features;
      result.refined.push_back(step("the refine step", stages.refine, p, g_updated, x_refine, start));
      result.coarse.push_back(std::move(coarse));
    }
    start = result.refined.back().coordinates;
    previous = result.refined.back().features;
  }
  result.snapshots = graphs.take();
  return result;
}

}  // namespace dyngraph::mp
