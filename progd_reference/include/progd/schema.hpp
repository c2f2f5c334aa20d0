#pragma once
/// \file
/// The node types and relations of ProgD's graphs, as compile-time schemas (a typo is a compile error):
///  - `LaneSchema`: lane nodes (centreline segments) with the four typed road relations (road GCN, node level);
///  - `PolylineSchema`: polylines (one per lane) with the lane-level road relations (road GCN, polyline level);
///  - `FusionSchema`: the static heterogeneous graph at t = 0 (FusionGCN): agent->agent, lane->agent,
///    agent->lane and the four lane->lane road relations;
///  - `DecoderSchema`: the decoder's snapshots G_p and G'_p: agent->agent and lane->agent.
/// Every node store of these graphs carries a "heading" attribute (N x 2: cos, sin): agents their present
/// heading, lanes their direction, polylines the direction from their first to their last node.

#include <string_view>

#include "dyngraph/core/schema.hpp"
#include "dyngraph/forecast/lane_graph.hpp"

namespace progd {

using dyngraph::forecast::LaneNode;
using dyngraph::forecast::LanePredecessor;
using dyngraph::forecast::LaneSuccessor;
using dyngraph::forecast::LaneLeft;
using dyngraph::forecast::LaneRight;

struct AgentNode {
  static constexpr std::string_view name = "agent";
};
struct PolylineNode {
  static constexpr std::string_view name = "polyline";
};
struct NearTag {
  static constexpr std::string_view name = "near";
};
struct CandidateTag {
  static constexpr std::string_view name = "candidate";
};

using AgentToAgent = dyngraph::Relation<AgentNode, NearTag, AgentNode>;
using LaneToAgent = dyngraph::Relation<LaneNode, CandidateTag, AgentNode>;
using AgentToLane = dyngraph::Relation<AgentNode, CandidateTag, LaneNode>;

using PolylinePredecessor = dyngraph::Relation<PolylineNode, dyngraph::forecast::PredecessorTag, PolylineNode>;
using PolylineSuccessor = dyngraph::Relation<PolylineNode, dyngraph::forecast::SuccessorTag, PolylineNode>;
using PolylineLeft = dyngraph::Relation<PolylineNode, dyngraph::forecast::LeftTag, PolylineNode>;
using PolylineRight = dyngraph::Relation<PolylineNode, dyngraph::forecast::RightTag, PolylineNode>;

using LaneSchema = dyngraph::forecast::LaneGraphSchema;
using PolylineSchema = dyngraph::Schema<dyngraph::NodeTypes<PolylineNode>,
                                        dyngraph::Relations<PolylinePredecessor, PolylineSuccessor, PolylineLeft, PolylineRight>>;
using FusionSchema =
    dyngraph::Schema<dyngraph::NodeTypes<AgentNode, LaneNode>,
                     dyngraph::Relations<AgentToAgent, LaneToAgent, AgentToLane, LanePredecessor, LaneSuccessor,
                                         LaneLeft, LaneRight>>;
using DecoderSchema = dyngraph::Schema<dyngraph::NodeTypes<AgentNode, LaneNode>, dyngraph::Relations<AgentToAgent, LaneToAgent>>;

template <class Scalar>
using LaneGraph = dyngraph::HeteroGraph<LaneSchema, Scalar>;
template <class Scalar>
using PolylineGraph = dyngraph::HeteroGraph<PolylineSchema, Scalar>;
template <class Scalar>
using FusionGraph = dyngraph::HeteroGraph<FusionSchema, Scalar>;
template <class Scalar>
using DecoderGraph = dyngraph::HeteroGraph<DecoderSchema, Scalar>;

/// Name of the per-node heading attribute (N x 2: cos, sin) every store of these graphs carries.
inline constexpr std::string_view kHeadingAttribute = "heading";

}  // namespace progd
