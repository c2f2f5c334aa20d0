#pragma once
/// \file
/// Umbrella header of the graph core: schema, node and relation stores, graphs, snapshots, sequences, batches,
/// mode replication.
#include "dyngraph/core/batch.hpp"
#include "dyngraph/core/hetero_graph.hpp"
#include "dyngraph/core/mode_replication.hpp"
#include "dyngraph/core/node_alignment.hpp"
#include "dyngraph/core/node_store.hpp"
#include "dyngraph/core/relation_store.hpp"
#include "dyngraph/core/schema.hpp"
#include "dyngraph/core/snapshot.hpp"
#include "dyngraph/core/snapshot_sequence.hpp"
#include "dyngraph/core/type_list.hpp"
