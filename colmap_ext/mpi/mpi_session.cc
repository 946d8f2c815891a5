#include "colmap_ext/mpi/mpi_session.h"

#include <sys/prctl.h>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <thread>

#ifdef COLMAP_EXT_WITH_MPI
#include <mpi.h>
#endif

namespace colmap_ext {
namespace {

// The number of ranks a launcher announced in the environment, 0 if none:
// OpenMPI's mpirun, PMI (MPICH, srun --mpi=pmi2) or PMIx (srun --mpi=pmix).
int LauncherSize() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"}) {
    if (const char* value = std::getenv(name)) return std::atoi(value);
  }
  // A PMIx launcher without a size variable announces the rank only: assume
  // several ranks and let MPI tell the size (MPI_Init with one rank is
  // harmless). OpenMPI sets PMIX_RANK too, but its size variable comes first.
  return std::getenv("PMIX_RANK") ? 2 : 0;
}

}  // namespace

MpiSession::MpiSession() {
  const int launcher_size = LauncherSize();
  if (launcher_size <= 1) return;
#ifdef COLMAP_EXT_WITH_MPI
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  initialized_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  MPI_Comm node;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_,
                      MPI_INFO_NULL, &node);
  MPI_Comm_size(node, &local_size_);
  MPI_Comm_free(&node);
  // mpirun starts each rank in a process group of its own, so a killed
  // mpirun (kill -9, a lost login) would leave them running: rank 0 would go
  // on writing the database while a rerun starts. Die with the launcher.
  prctl(PR_SET_PDEATHSIG, SIGKILL);
#else
  if (launcher_size > 1) {
    throw std::runtime_error(
        "started as " + std::to_string(launcher_size) +
        " MPI ranks, but this colmap was built without MPI; install Debian's "
        "libopenmpi-dev and rebuild (scripts/setup.sh), or run without mpirun");
  }
#endif
}

MpiSession::~MpiSession() {
#ifdef COLMAP_EXT_WITH_MPI
  if (initialized_) MPI_Finalize();
#endif
}

int MpiSession::ThreadsPerRank(const int threads) const {
  if (threads > 0) return threads;
  const int cores = static_cast<int>(std::thread::hardware_concurrency());
  return std::max(1, cores / local_size_);
}

}  // namespace colmap_ext
