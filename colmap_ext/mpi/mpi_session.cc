#include "colmap_ext/mpi/mpi_session.h"

#include <sys/prctl.h>

#include <algorithm>
#include <climits>
#include <csignal>
#include <cstdint>
#include <cstring>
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

void MpiSession::Send(const int rank, const int tag, const int job_id,
                      const std::string& data) const {
  // A message is the job id (4 bytes) followed by the data.
  std::string message(sizeof(int32_t), '\0');
  const int32_t id = job_id;
  std::memcpy(message.data(), &id, sizeof(id));
  message += data;
  if (message.size() > static_cast<size_t>(INT_MAX)) {
    throw std::runtime_error("a job result of " + std::to_string(data.size()) +
                             " bytes exceeds MPI's 2 GiB message limit; lower "
                             "the block size");
  }
#ifdef COLMAP_EXT_WITH_MPI
  MPI_Send(message.data(), static_cast<int>(message.size()), MPI_BYTE, rank,
           tag, MPI_COMM_WORLD);
#else
  (void)rank;
  (void)tag;
  throw std::runtime_error("this colmap was built without MPI");
#endif
}

bool MpiSession::Poll(const int source, MpiMessage* message) const {
#ifdef COLMAP_EXT_WITH_MPI
  int flag = 0;
  MPI_Status status;
  MPI_Iprobe(source == kAnyRank ? MPI_ANY_SOURCE : source, MPI_ANY_TAG,
             MPI_COMM_WORLD, &flag, &status);
  if (!flag) return false;
  int count = 0;
  MPI_Get_count(&status, MPI_BYTE, &count);
  std::string bytes(static_cast<size_t>(count), '\0');
  MPI_Recv(bytes.data(), count, MPI_BYTE, status.MPI_SOURCE, status.MPI_TAG,
           MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  message->tag = status.MPI_TAG;
  message->from = status.MPI_SOURCE;
  int32_t id = 0;
  if (bytes.size() >= sizeof(id)) std::memcpy(&id, bytes.data(), sizeof(id));
  message->job_id = id;
  message->data = bytes.size() >= sizeof(id) ? bytes.substr(sizeof(id)) : "";
  return true;
#else
  (void)source;
  (void)message;
  return false;
#endif
}

}  // namespace colmap_ext
