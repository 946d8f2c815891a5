// The MPI job this process is a rank of, when a launcher (mpirun, or srun
// with PMI/PMIx) started it; otherwise a job of one rank and MPI is never
// initialised, so a plain `colmap ...` behaves exactly as without MPI.
// Only the thread that created the session may call MPI (FUNNELED).
#pragma once

namespace colmap_ext {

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

 private:
  bool initialized_ = false;
  int rank_ = 0;
  int size_ = 1;
  int local_size_ = 1;
};

}  // namespace colmap_ext
