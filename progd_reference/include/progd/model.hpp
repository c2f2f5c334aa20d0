#pragma once
/// \file
/// `progd::Model`: the whole ProgD network (paper Fig. 1) composed from its blocks: agent Transformer, road GCN,
/// FusionGCN (the encoder, Sec. 3.2) and the progressive multiscale decoder (Sec. 3.3), plus its training
/// objective (Sec. 3.4, progd/losses.hpp).
///
///     encode:  a_i = AgentEncoder(history);  lanes = RoadGcn(lane graph);  (h, lanes) = FusionGcn(a, lanes)
///     decode:  DecoderOutputs = ProgressiveDecoder(h of the targets, lanes)
///
/// The FusionGCN's last layer runs on the rows the decoder reads only (FusionReadRows): the targets' agent rows
/// and the lanes decoder_read_lanes names (the union of the targets' candidate sets, none without lane->agent
/// edges in the decoder). The fused lanes the decoder gets are L x d with the fused features on those rows and
/// zeros on every other row; the decoder's outputs are those of the full FusionGCN.
///
/// Parameters live in a caller-owned ParameterStore under `prefix` (names in docs/progd.md), initialised from
/// Config::seed, so two models built from one config are identical. The store must outlive the model.
/// Thread safety: forward and loss are const; several threads may run them on their own tapes at once.

#include <string>

#include "progd/agent_encoder.hpp"
#include "progd/explicit_instantiation.hpp"
#include "progd/fusion_gcn.hpp"
#include "progd/losses.hpp"
#include "progd/progressive_decoder.hpp"
#include "progd/road_gcn.hpp"
#include "progd/scene_batch.hpp"

namespace progd {

/// Options of one forward pass.
struct ForwardOptions {
  bool record_snapshots = false;  ///< keep every G_p and G'_p in DecoderOutputs::snapshots
  nn::Rng* dropout = nullptr;     ///< the dropout generator (training); null: no dropout
};

template <class Scalar = float>
class Model : public nn::Module<Scalar> {
public:
  Model(ad::ParameterStore<Scalar>& store, const Config& config, std::string prefix = "")
      : Model(store, config, std::move(prefix), validated_rng(config)) {}
  ~Model();

  const Config& config() const noexcept { return config_; }

  /// Runs the network on a batch (see the file comment).
  DecoderOutputs<Scalar> forward(ad::Tape<Scalar>& tape, const SceneBatch<Scalar>& b,
                                 const ForwardOptions& options = {}) const;

  /// The training objective of `outputs` against the batch's ground truth (Config::loss weights). Throws
  /// dyngraph::Error if the batch has no ground truth.
  LossTerms<Scalar> loss(const SceneBatch<Scalar>& b, const DecoderOutputs<Scalar>& outputs) const;

private:
  Model(ad::ParameterStore<Scalar>& store, const Config& config, std::string prefix, nn::Rng rng);

  static nn::Rng validated_rng(const Config& c) {
    c.validate();
    return nn::Rng(c.seed);
  }

  Config config_;
  AgentEncoder<Scalar> agent_encoder_;
  RoadGcn<Scalar> road_gcn_;
  FusionGcn<Scalar> fusion_;
  ProgressiveDecoder<Scalar> decoder_;
};

// The bodies are outside the class, so they are not inline: with dyngraph::progd_compiled (extern Model<float>,
// below) a translation unit that builds or runs the model instantiates none of the network's blocks; inline
// members would be instantiated anyway, for inlining (progd/explicit_instantiation.hpp).
template <class Scalar>
Model<Scalar>::Model(ad::ParameterStore<Scalar>& store, const Config& config, std::string prefix, nn::Rng rng)
    : nn::Module<Scalar>(store, std::move(prefix)),
      config_(config),
      agent_encoder_(store, this->child_name("agent_encoder"), config, rng),
      road_gcn_(store, this->child_name("road_gcn"), config, rng),
      fusion_(store, this->child_name("fusion"), config, rng),
      decoder_(store, this->child_name("decoder"), config, rng) {}

// Declared, so that the destruction of every block is in the library too (an implicit destructor is inline).
template <class Scalar>
Model<Scalar>::~Model() = default;

template <class Scalar>
DecoderOutputs<Scalar> Model<Scalar>::forward(ad::Tape<Scalar>& tape, const SceneBatch<Scalar>& b,
                                              const ForwardOptions& options) const {
  const ad::Var<Scalar> motion = agent_encoder_.forward(tape, b.history, b.history_padding, options.dropout);
  dyngraph::mp::NodeFeatures<FusionSchema, Scalar> x;
  x.template get<AgentNode>() = motion;
  x.template get<LaneNode>() = road_gcn_.forward(tape, b.lane_graph, b.polyline_graph, b.polyline_of);
  const std::vector<Index> read_lanes = decoder_read_lanes(b.replicated_candidates, b.num_lanes(), config_.decoder);
  x = fusion_.forward(tape, b.fusion_graph, x, {.agents = b.targets, .lanes = read_lanes});
  const ad::Var<Scalar> lanes = ad::scatter_add_rows(x.template get<LaneNode>(), read_lanes, b.num_lanes());
  return decoder_.forward(tape, b, x.template get<AgentNode>(), lanes, options.record_snapshots);
}

template <class Scalar>
LossTerms<Scalar> Model<Scalar>::loss(const SceneBatch<Scalar>& b, const DecoderOutputs<Scalar>& outputs) const {
  if (!b.has_future()) throw dyngraph::Error("ProgD loss: the batch has no ground truth future");
  LossWeights w{.mid = config_.loss.mid, .marginal = config_.loss.marginal,
                .classification = config_.loss.classification};
  return progd_loss<Scalar>(b.replication, config_.steps_per_snapshot, outputs.joint, outputs.coarse,
                            outputs.marginal, outputs.logits, LossTargets<Scalar>{b.future, b.future_valid}, w);
}

// The float instantiations of this header: extern with PROGD_COMPILED, defined once in the
// dyngraph::progd_compiled library (see progd/explicit_instantiation.hpp).
#define PROGD_INSTANTIATIONS_MODEL(PREFIX, Scalar) \
  PREFIX template class Model<Scalar>;
PROGD_EXTERN_FLOAT(PROGD_INSTANTIATIONS_MODEL)

}  // namespace progd
