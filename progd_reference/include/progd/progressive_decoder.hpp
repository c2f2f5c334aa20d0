#pragma once
/// \file
/// `progd::ProgressiveDecoder` (paper Sec. 3.3): K learnable scenario embeddings (h_ik = h_i + m_k), the
/// temporal module, the marginal head, and the progressive multiscale loop over P = T_f / tau snapshots run by
/// the library's dyngraph::mp::run_progressive. For every snapshot p, for all modes and scenarios at once:
///   construct G_p   agent nodes at c_i,p-1 (the observed c_i0 for p = 1); agent->agent fully connected within
///                   each (scenario, mode) block; lane->agent for DFS candidates with ||c_i,p-1 - c_l||_1 < eps
///   enter           x_ip = Linear(the tau tokens of the interval) + z'_i,p-1 (h_ik for p = 1)
///   coarse          z_ip = HeteroConv_1p(G_p); coarse head -> midpoint and last position (offsets from c_i,p-1)
///   update G'_p     agents moved to the coarse last position, lane->agent edges rebuilt; x'_ip = z_ip +
///                   MLP(coarse offsets)
///   refine          z'_ip = HeteroConv_2p(G'_p); joint head -> the tau positions (offsets from c_i,p-1);
///                   c_i,p = the refined position at t = tau p
/// Each p has its own weights (paper: "both graph convolution modules contain T_f / tau layers"). The mode
/// head pools z'_i,P into one logit per mode. Ablation switches (Config::decoder): no temporal module, static
/// graphs (G_1 for every p), no graphs (heads on the tokens), one relation only, no multiscale (one layer on
/// G_p, then the joint head).
///
/// Positions are absolute scene-frame metres, differentiable through the chain c_i,p = c_i,p-1 + offsets;
/// graph construction reads their values (edges and edge geometry carry no gradient). With
/// decoder.constant_velocity_offsets every head's output is added to the constant-velocity displacement over
/// its steps (progd/constant_velocity_prior.hpp) before it becomes an offset: the offsets of the paper, but
/// zero head outputs extrapolate the present velocity. The update MLP reads the coarse offsets so formed.
/// Rows: R = K n replicated targets in SceneBatch::replication order. Parameters: `mode_embeddings` (K x d),
/// `temporal.*`, `marginal_head.*`, `snapshots.<p>.{enter, coarse_layer, coarse_head, update, refine_layer,
/// joint_head}.*`, `mode_head.*`.

#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include "dyngraph/edges.hpp"
#include "dyngraph/core/snapshot_sequence.hpp"
#include "dyngraph/mp.hpp"
#include "dyngraph/mp/progressive.hpp"
#include "progd/constant_velocity_prior.hpp"
#include "progd/explicit_instantiation.hpp"
#include "progd/fusion_gcn.hpp"
#include "progd/heads.hpp"
#include "progd/scene_batch.hpp"
#include "progd/temporal_module.hpp"

namespace progd {

/// What the decoder predicts for a batch (R replicated rows, B scenarios).
template <class Scalar>
struct DecoderOutputs {
  ad::Var<Scalar> joint;     ///< R x 2 T_f: joint positions (x_1, y_1, ..., x_Tf, y_Tf), scene frame, metres
  ad::Var<Scalar> coarse;    ///< R x 4 P: per p the coarse midpoint then last point; invalid without multiscale
  ad::Var<Scalar> marginal;  ///< R x 2 T_f: the marginal predictions (mode k of agent i on row (b, k, i))
  ad::Var<Scalar> logits;    ///< B x K mode logits
  /// G_1, G'_1, G_2, G'_2, ... (only G_p without multiscale; empty when not recorded or without graphs).
  dyngraph::SnapshotSequence<DecoderSchema, Scalar> snapshots;
};

/// The decoder snapshot at agent coordinates `agents` (R x 2 metres) for batch `b` (see the file comment).
template <class Scalar>
DecoderGraph<Scalar> decoder_snapshot(const SceneBatch<Scalar>& b, const DecoderConfig& d, const Coordinates& agents,
                                      const RowMatrix<Scalar>& agent_headings) {
  DecoderGraph<Scalar> g;
  auto agent_store = dyngraph::NodeStore<Scalar>::with_coordinates(agents);
  agent_store.set_attribute(std::string(kHeadingAttribute), agent_headings);
  g.template set_nodes<AgentNode>(std::move(agent_store));
  const auto& lanes = b.lane_graph.template nodes<LaneNode>();
  auto lane_store = dyngraph::NodeStore<Scalar>::with_coordinates(lanes.coordinates());
  lane_store.set_attribute(std::string(kHeadingAttribute), lanes.attribute(kHeadingAttribute));
  g.template set_nodes<LaneNode>(std::move(lane_store));
  if (d.agent_agent)
    g.template set_edges<AgentToAgent>(dyngraph::to_relation_store<Scalar>(
        dyngraph::block_fully_connected_edges(agents, dyngraph::RowBlocks{b.replication.block_offsets()}, d.agent_radius_m),
        dyngraph::DistanceAttribute::none));
  if (d.lane_agent) {
    dyngraph::RadiusOptions near{.radius = d.lane_radius_m, .metric = dyngraph::Metric::l1};
    near.boundary = d.lane_radius_inclusive ? dyngraph::Boundary::inclusive : dyngraph::Boundary::strict;
    g.template set_edges<LaneToAgent>(dyngraph::to_relation_store<Scalar>(
        dyngraph::candidate_radius_edges(lanes.coordinates(), agents, b.replicated_candidates, near),
        dyngraph::DistanceAttribute::none));
  }
  return g;
}

/// The lane rows the decoder's layers can read (ascending): the sources of every lane->agent edge
/// decoder_snapshot can build, i.e. the union of the replicated targets' candidate lists `replicated_candidates`,
/// or none when the decoder builds no lane->agent edges (no graphs, or decoder.lane_agent off). The lanes are
/// not updated in the decoder, so no other lane row reaches its outputs.
inline std::vector<Index> decoder_read_lanes(const dyngraph::CandidateLists& replicated_candidates, Index num_lanes,
                                             const DecoderConfig& d) {
  std::vector<Index> rows;
  if (d.graphs == DecoderGraphs::none || !d.lane_agent) return rows;
  std::vector<char> read(static_cast<std::size_t>(num_lanes), 0);
  for (Index l : replicated_candidates.indices) read[static_cast<std::size_t>(l)] = 1;
  for (Index l = 0; l < num_lanes; ++l)
    if (read[static_cast<std::size_t>(l)]) rows.push_back(l);
  return rows;
}

template <class Scalar = float>
class ProgressiveDecoder : public nn::Module<Scalar> {
public:
  using Features = dyngraph::mp::NodeFeatures<DecoderSchema, Scalar>;

  ProgressiveDecoder(ad::ParameterStore<Scalar>& store, std::string prefix, const Config& c, nn::Rng& rng);

  /// Decodes the targets of `b`: h (n x d, the fused features of the targets) and the lane embeddings
  /// (L x d). `record`: keep every G_p and G'_p in the outputs.
  DecoderOutputs<Scalar> forward(ad::Tape<Scalar>& tape, const SceneBatch<Scalar>& b, ad::Var<Scalar> h,
                                 ad::Var<Scalar> lanes, bool record) const;

private:
  struct SnapshotModules {
    nn::Linear<Scalar> enter;                                          // tau d -> d
    std::optional<dyngraph::mp::HeteroConv<DecoderSchema, Scalar>> coarse_layer;  // layer 1_p on G_p
    std::optional<nn::MLP<Scalar>> coarse_head;                        // d -> 4
    std::optional<nn::MLP<Scalar>> update;                             // 4 -> d
    std::optional<dyngraph::mp::HeteroConv<DecoderSchema, Scalar>> refine_layer;  // layer 2_p on G'_p
    std::optional<nn::MLP<Scalar>> joint_head;                         // d -> 2 tau
  };

  // The 1-based future steps first..last.
  static std::vector<Index> step_range(Index first, Index last);

  // The last (x, y) of a row of positions, as coordinates for the next graph.
  static Coordinates last_point(ad::Var<Scalar> points);

  Config c_;
  ad::Parameter<Scalar>* mode_embeddings_;
  TemporalModule<Scalar> temporal_;
  MarginalHead<Scalar> marginal_head_;
  ModeHead<Scalar> mode_head_;
  std::vector<SnapshotModules> snapshots_;
};

// The bodies are outside the class, so they are not inline: with dyngraph::progd_compiled (extern
// instantiation, below) a translation unit that uses the block does not compile them again.
template <class Scalar>
ProgressiveDecoder<Scalar>::ProgressiveDecoder(ad::ParameterStore<Scalar>& store, std::string prefix, const Config& c,
                                               nn::Rng& rng)
    : nn::Module<Scalar>(store, std::move(prefix)),
      c_(c),
      mode_embeddings_(&this->add_parameter("mode_embeddings", nn::normal_init<Scalar>(c.modes, c.hidden, 1.0, rng))),
      temporal_(store, this->child_name("temporal"), c, rng),
      marginal_head_(store, this->child_name("marginal_head"), c.hidden, c.future_steps, rng),
      mode_head_(store, this->child_name("mode_head"), c.hidden, c.modes, rng) {
  const Index d = c.hidden, tau = c.steps_per_snapshot;
  const bool graphs = c.decoder.graphs != DecoderGraphs::none;
  auto layer_options = [&] {
    auto o = hetero_layer_options(c, {d, d});
    o.updated_types = {true, false};  // lanes only send: no lane transform in the decoder
    return o;
  };
  for (Index p = 0; p < c.num_snapshots(); ++p) {
    const std::string s = "snapshots." + std::to_string(p) + ".";
    SnapshotModules m{nn::Linear<Scalar>(store, this->child_name(s + "enter"), tau * d, d, rng), {}, {}, {}, {}, {}};
    if (c.decoder.multiscale) {
      m.coarse_layer.emplace(store, this->child_name(s + "coarse_layer"), layer_options(), rng);
      m.coarse_head.emplace(store, this->child_name(s + "coarse_head"), head_options(d, d, 4, 2), rng);
      m.update.emplace(store, this->child_name(s + "update"), head_options(4, d, d, 2), rng);
    }
    if (graphs) m.refine_layer.emplace(store, this->child_name(s + "refine_layer"), layer_options(), rng);
    m.joint_head.emplace(store, this->child_name(s + "joint_head"), head_options(d, d, 2 * tau, 3), rng);
    snapshots_.push_back(std::move(m));
  }
}

template <class Scalar>
DecoderOutputs<Scalar> ProgressiveDecoder<Scalar>::forward(ad::Tape<Scalar>& tape, const SceneBatch<Scalar>& b,
                                                           ad::Var<Scalar> h, ad::Var<Scalar> lanes,
                                                           bool record) const {
  const dyngraph::ModeReplication& rep = b.replication;
  const std::vector<Index> source = rep.source_rows(), modes = rep.mode_of_rows();
  const ad::Var<Scalar> h_k = ad::gather_add_rows(h, source, tape.param(*mode_embeddings_), modes);  // h_i + m_k
  const ad::Var<Scalar> tokens = temporal_.forward(tape, h_k);
  const Index R = rep.num_rows(), tau = c_.steps_per_snapshot, d = c_.hidden;
  Coordinates start(R, 2);
  RowMatrix<Scalar> headings(R, 2);
  for (Index r = 0; r < R; ++r) {
    start.row(r) = b.target_positions.row(source[static_cast<std::size_t>(r)]);
    headings.row(r) = b.target_headings.row(source[static_cast<std::size_t>(r)]);
  }
  DecoderOutputs<Scalar> out;
  const ad::Var<Scalar> present = tape.constant(start.template cast<Scalar>());
  const std::vector<Index> future = step_range(1, c_.future_steps);
  const RowMatrix<Scalar> velocity_motion = c_.decoder.constant_velocity_offsets
                                                ? constant_velocity_displacements(b, c_.dt)
                                                : RowMatrix<Scalar>::Zero(b.num_targets(), 2 * c_.future_steps);
  // What the heads' outputs are offsets from, as tape constants: the motion over `steps` since step `from`.
  const auto reference = [&](ad::Tape<Scalar>& t, Index from, const std::vector<Index>& steps) {
    return t.constant(displacement_since(velocity_motion, source, from, steps));
  };
  out.marginal = marginal_head_.forward(tape, tokens, present, reference(tape, 0, future));
  const ad::Var<Scalar> wide_tokens = ad::reshape(tokens, R, c_.future_steps * d);

  // The loop. `origin` is c_i,p-1 as a tape variable (the positions are a differentiable chain).
  ad::Var<Scalar> origin = present;
  std::vector<ad::Var<Scalar>> joint, coarse;
  const bool graphs = c_.decoder.graphs != DecoderGraphs::none;
  dyngraph::mp::ProgressiveStages<DecoderSchema, AgentNode, Scalar> stages;
  DecoderConfig edges = c_.decoder;
  if (!graphs) edges.agent_agent = edges.lane_agent = false;  // heads on the tokens: no edges to build
  stages.construct = [&](Index, const Coordinates& agents) { return decoder_snapshot(b, edges, agents, headings); };
  if (c_.decoder.graphs == DecoderGraphs::static_first) stages.graphs = dyngraph::mp::ProgressiveGraphs::static_first;
  stages.enter = [&](ad::Tape<Scalar>& t, Index p, const Features& previous) {
    Features x = previous;
    const ad::Var<Scalar> interval =
        snapshots_[static_cast<std::size_t>(p)].enter.forward(t, ad::slice_cols(wide_tokens, p * tau * d, tau * d));
    x.template get<AgentNode>() = ad::add(interval, previous.template get<AgentNode>());
    return x;
  };
  stages.coarse = [&](ad::Tape<Scalar>& t, Index p, const DecoderGraph<Scalar>& g, const Features& x,
                      const Coordinates&) {
    const SnapshotModules& m = snapshots_[static_cast<std::size_t>(p)];
    Features z = m.coarse_layer->forward(t, g, x);
    const Index mid = tau * p + std::max<Index>(tau / 2, 1), last = tau * (p + 1);
    const ad::Var<Scalar> offsets =
        ad::add(m.coarse_head->forward(t, z.template get<AgentNode>()), reference(t, tau * p, {mid, last}));
    const ad::Var<Scalar> points = add_origin(t, origin, offsets);
    coarse.push_back(points);
    return dyngraph::mp::StepResult<DecoderSchema, Scalar>{z, offsets, last_point(points)};
  };
  stages.between = [&](ad::Tape<Scalar>& t, Index p, const dyngraph::mp::StepResult<DecoderSchema, Scalar>& s) {
    Features x = s.features;
    x.template get<AgentNode>() = ad::add(s.features.template get<AgentNode>(),
                                          snapshots_[static_cast<std::size_t>(p)].update->forward(t, s.output));
    return x;
  };
  stages.refine = [&](ad::Tape<Scalar>& t, Index p, const DecoderGraph<Scalar>& g, const Features& x,
                      const Coordinates&) {
    const SnapshotModules& m = snapshots_[static_cast<std::size_t>(p)];
    const Features z = graphs ? m.refine_layer->forward(t, g, x) : x;
    const ad::Var<Scalar> offsets = ad::add(m.joint_head->forward(t, z.template get<AgentNode>()),
                                            reference(t, tau * p, step_range(tau * p + 1, tau * (p + 1))));
    const ad::Var<Scalar> points = add_origin(t, origin, offsets);
    joint.push_back(points);
    origin = ad::slice_cols(points, 2 * tau - 2, 2);
    return dyngraph::mp::StepResult<DecoderSchema, Scalar>{z, points, last_point(points)};
  };
  if (!c_.decoder.multiscale) stages.coarse = nullptr;

  Features initial;
  initial.template get<AgentNode>() = h_k;
  initial.template get<LaneNode>() = lanes;
  auto result = dyngraph::mp::run_progressive(tape, stages, c_.num_snapshots(), tau, start, initial, record && graphs);
  out.joint = ad::concat_cols(joint);
  if (!coarse.empty()) out.coarse = ad::concat_cols(coarse);
  out.logits = mode_head_.forward(tape, result.refined.back().features.template get<AgentNode>(), rep.block_of_rows(),
                                  rep.num_scenarios());
  out.snapshots = std::move(result.snapshots);
  return out;
}

template <class Scalar>
std::vector<Index> ProgressiveDecoder<Scalar>::step_range(Index first, Index last) {
  std::vector<Index> steps;
  for (Index t = first; t <= last; ++t) steps.push_back(t);
  return steps;
}

template <class Scalar>
Coordinates ProgressiveDecoder<Scalar>::last_point(ad::Var<Scalar> points) {
  return points.value().rightCols(2).template cast<double>();
}

// The float instantiations of this header: extern with PROGD_COMPILED, defined once in the
// dyngraph::progd_compiled library (see progd/explicit_instantiation.hpp).
#define PROGD_INSTANTIATIONS_PROGRESSIVE_DECODER(PREFIX, Scalar) \
  PREFIX template struct DecoderOutputs<Scalar>; \
  PREFIX template DecoderGraph<Scalar> decoder_snapshot<Scalar>(const SceneBatch<Scalar>&, const DecoderConfig&, const Coordinates&, const RowMatrix<Scalar>&); \
  PREFIX template class ProgressiveDecoder<Scalar>;
PROGD_EXTERN_FLOAT(PROGD_INSTANTIATIONS_PROGRESSIVE_DECODER)

}  // namespace progd
