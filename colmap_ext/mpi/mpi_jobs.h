// Dynamic scheduling of jobs over the ranks of an MPI session: rank 0 hands
// the next job to whichever rank is free (itself included, on a second
// thread), receives each result and handles it on its own thread -- the only
// one that talks MPI, and for the commands the only one that writes the
// database. Jobs and results are byte strings; what they mean is the
// caller's (pair_matching.cc, parallel_mapper_command.cc).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "colmap_ext/mpi/mpi_session.h"
#include "common/stop.h"

namespace colmap_ext {

// Runs one job (its data) on any rank and returns its result; throws on
// failure.
using MpiJobFunction = std::function<std::string(const std::string& data)>;
// Rank 0: the data of job `job_id` for `rank`, made when it is handed out
// (so it can leave out what that rank already holds).
using MpiJobMaker = std::function<std::string(int job_id, int rank)>;
// Rank 0, for each finished job in the order they finish.
using MpiResultHandler =
    std::function<void(int job_id, const std::string& result, int rank)>;

// What a Run() cost rank 0 and the network, for the log and benchmarks.
struct MpiJobStats {
  size_t num_jobs = 0;
  size_t bytes_sent = 0;      // job data to the other ranks
  size_t bytes_received = 0;  // their results
  double busy_seconds = 0;    // rank 0 making jobs and handling results
  double seconds = 0;         // the whole Run()
};

// Rank 0's side. Without a distributed session the jobs run one by one on
// the calling thread.
class MpiJobScheduler {
 public:
  MpiJobScheduler(const MpiSession* session, MpiJobFunction local);
  // Ends the other ranks' ServeMpiJobs loops (also when unwinding an error).
  ~MpiJobScheduler();
  MpiJobScheduler(const MpiJobScheduler&) = delete;
  MpiJobScheduler& operator=(const MpiJobScheduler&) = delete;

  // Runs jobs 0 .. num_jobs - 1, handed out in that order, and calls
  // `handle` as each finishes. When `stop` fires no further job starts; the running ones are
  // finished and handled, then it returns false. A job that throws (on any
  // rank) stops the others the same way and is rethrown as
  // std::runtime_error naming the rank.
  bool Run(int num_jobs, const MpiJobMaker& make, const MpiResultHandler& handle,
           const StopCallback& stop);

  // Of the last Run().
  const MpiJobStats& Stats() const { return stats_; }

 private:
  class Round;  // one distributed Run()

  MpiJobStats stats_;
  const MpiSession* session_;
  MpiJobFunction local_;
};

// Every other rank: runs the jobs rank 0 sends until its scheduler ends.
// A job that throws is reported to rank 0, which decides.
void ServeMpiJobs(const MpiSession& session, const MpiJobFunction& run);

}  // namespace colmap_ext
