// The MPI job this process is a rank of, when a launcher (mpirun, or srun
// with PMI/PMIx) started it; otherwise a job of one rank and MPI is never
// initialised, so a plain `colmap ...` behaves exactly as without MPI.
// Only the thread that created the session may call MPI (FUNNELED).
#pragma once

#include <string>

namespace colmap_ext {

// One point-to-point message between ranks: a tag, the sender, a job id and
// the job's bytes.
struct MpiMessage {
  int tag = 0, from = 0, job_id = 0;
  std::string data;
};

// Every call into MPI lives in mpi_session.cc, the one file that knows
// whether this build has MPI.
class MpiSession {
 public:
  // Throws std::runtime_error when started as several ranks by a launcher
  // but this build has no MPI (each rank would otherwise run the whole
  // command and write the database at the same time).
  MpiSession();
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  int Rank() const { return rank_; }
  int Size() const { return size_; }
  // Ranks of this job on this node (they share its cores).
  int LocalSize() const { return local_size_; }
  bool IsDistributed() const { return size_ > 1; }
  bool IsCoordinator() const { return rank_ == 0; }

  // Threads for one rank when the user left a thread count at -1 (COLMAP's
  // "all cores"): this node's cores shared among its ranks; else `threads`.
  int ThreadsPerRank(int threads) const;

  // Sends the job id and `data` to `rank` (blocking until MPI has taken
  // them); throws std::runtime_error above MPI's 2 GiB message limit or
  // without MPI in this build.
  void Send(int rank, int tag, int job_id, const std::string& data) const;
  // Receives one waiting message from `source` (kAnyRank: from any rank), if
  // there is one; false without MPI.
  static constexpr int kAnyRank = -1;
  bool Poll(int source, MpiMessage* message) const;

 private:
  bool initialized_ = false;
  int rank_ = 0;
  int size_ = 1;
  int local_size_ = 1;
};

}  // namespace colmap_ext
