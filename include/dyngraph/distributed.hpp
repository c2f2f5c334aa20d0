#pragma once
/// \file
/// Umbrella header of the distributed module (namespace dyngraph::distributed): train::fit over several
/// processes with MPI. Needs the dyngraph::mpi CMake target (DYNGRAPH_MPI); see docs/training.md, "Training on
/// several machines". The MPI-free seam it implements is train::Communicator (dyngraph/train/communicator.hpp).
#include "dyngraph/distributed/mpi_communicator.hpp"
#include "dyngraph/distributed/mpi_session.hpp"
