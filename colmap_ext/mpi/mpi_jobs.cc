#include "colmap_ext/mpi/mpi_jobs.h"

#include <chrono>
#include <exception>
#include <utility>
#include <vector>
#include <future>
#include <iostream>
#include <stdexcept>
#include <thread>


namespace colmap_ext {

namespace {

enum Tag : int { kJob = 1, kResult = 2, kFailed = 3, kEnd = 4 };

// How long an idle loop sleeps between polls: rank 0 answers within a
// millisecond; the other ranks, idle while rank 0 retrieves or merges, take
// no noticeable CPU from it.
constexpr auto kCoordinatorPoll = std::chrono::milliseconds(1);
constexpr auto kWorkerPoll = std::chrono::milliseconds(5);

}  // namespace

// One Run() over the ranks: which rank is busy, the job rank 0 runs itself
// (on a second thread), and the first failure. Every job handed out is
// finished and handled before it ends, also on failure: a rank's unreceived
// result would block it forever.
class MpiJobScheduler::Round {
 public:
  Round(MpiJobScheduler* scheduler, int num_jobs, const MpiJobMaker& make,
        const MpiResultHandler& handle, const StopCallback& stop)
      : s_(scheduler), num_jobs_(num_jobs), make_(make), handle_(handle),
        stop_(stop), busy_(static_cast<size_t>(scheduler->session_->Size()), false) {}

  // False when stopped; rethrows the first failure of a round not stopped.
  bool Run() {
    while (true) {
      bool active = StartRemoteJobs();
      active = StartLocalJob() || active;
      active = CollectRemoteResult() || active;
      active = CollectLocalResult() || active;
      if (num_remote_ == 0 && !local_.valid() && !CanStart()) break;
      if (!active) std::this_thread::sleep_for(kCoordinatorPoll);
    }
    return Finish();
  }

 private:
  bool CanStart() {
    if (!stopped_ && stop_ && stop_()) stopped_ = true;
    return next_ < num_jobs_ && !failure_ && !stopped_;
  }
  void Record(std::exception_ptr error) {
    if (!failure_) failure_ = std::move(error);
  }
  // Rank 0's own work (making jobs, handling results), into busy_seconds.
  template <typename Body>
  void Timed(Body&& body) {
    const auto t0 = std::chrono::steady_clock::now();
    body();
    s_->stats_.busy_seconds += std::chrono::duration<double>(
                                   std::chrono::steady_clock::now() - t0)
                                   .count();
  }

  bool StartRemoteJobs() {
    bool started = false;
    for (int rank = 1; rank < s_->session_->Size(); ++rank) {
      if (busy_[rank] || !CanStart()) continue;
      try {
        std::string data;
        Timed([&] { data = make_(next_, rank); });
        s_->stats_.bytes_sent += data.size();
        s_->session_->Send(rank, kJob, next_, data);
      } catch (...) {
        Record(std::current_exception());
        continue;
      }
      ++next_;
      busy_[rank] = true;
      ++num_remote_;
      started = true;
    }
    return started;
  }

  bool StartLocalJob() {
    if (local_.valid() || !CanStart()) return false;
    try {
      std::string data;
      Timed([&] { data = make_(next_, 0); });
      local_ = std::async(std::launch::async, s_->local_, std::move(data));
      local_id_ = next_++;
    } catch (...) {
      Record(std::current_exception());
    }
    return true;
  }

  bool CollectRemoteResult() {
    MpiMessage message;
    if (num_remote_ == 0 || !s_->session_->Poll(MpiSession::kAnyRank, &message)) {
      return false;
    }
    busy_[message.from] = false;
    --num_remote_;
    try {
      if (message.tag != kResult) {
        throw std::runtime_error("rank " + std::to_string(message.from) + ": " +
                                 message.data);
      }
      s_->stats_.bytes_received += message.data.size();
      Timed([&] { handle_(message.job_id, message.data, message.from); });
    } catch (...) {
      Record(std::current_exception());
    }
    return true;
  }

  bool CollectLocalResult() {
    if (!local_.valid() ||
        local_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
      return false;
    }
    try {
      const std::string result = local_.get();
      Timed([&] { handle_(local_id_, result, 0); });
    } catch (...) {
      Record(std::current_exception());
    }
    return true;
  }

  bool Finish() {
    if (failure_ && !stopped_) std::rethrow_exception(failure_);
    if (failure_) {
      // Most likely the stop itself (a rank interrupted mid-job), but it may
      // be a real fault: say so rather than drop it; the run ends as stopped.
      try {
        std::rethrow_exception(failure_);
      } catch (const std::exception& error) {
        std::cerr << "WARNING: a job failed while stopping: " << error.what()
                  << std::endl;
      } catch (...) {
        std::cerr << "WARNING: a job failed while stopping" << std::endl;
      }
    }
    return !stopped_;
  }

  MpiJobScheduler* s_;
  const int num_jobs_;
  const MpiJobMaker& make_;
  const MpiResultHandler& handle_;
  const StopCallback& stop_;
  std::vector<bool> busy_;
  std::exception_ptr failure_;
  bool stopped_ = false;
  int next_ = 0;
  std::future<std::string> local_;
  int local_id_ = -1;
  int num_remote_ = 0;
};

MpiJobScheduler::MpiJobScheduler(const MpiSession* session,
                                 MpiJobFunction local)
    : session_(session), local_(std::move(local)) {}

MpiJobScheduler::~MpiJobScheduler() {
  if (!session_->IsDistributed()) return;
  for (int rank = 1; rank < session_->Size(); ++rank) {
    try {
      session_->Send(rank, kEnd, 0, "");
    } catch (...) {
    }
  }
}

bool MpiJobScheduler::Run(const int num_jobs, const MpiJobMaker& make,
                          const MpiResultHandler& handle,
                          const StopCallback& stop) {
  stats_ = MpiJobStats();
  stats_.num_jobs = static_cast<size_t>(num_jobs);
  const auto start = std::chrono::steady_clock::now();
  bool finished = true;
  if (session_->IsDistributed()) {
    finished = Round(this, num_jobs, make, handle, stop).Run();
  } else {
    for (int job = 0; job < num_jobs && finished; ++job) {
      if (stop && stop()) {
        finished = false;
        break;
      }
      handle(job, local_(make(job, 0)), 0);
    }
  }
  stats_.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return finished;
}

void ServeMpiJobs(const MpiSession& session, const MpiJobFunction& run) {
  if (!session.IsDistributed() || session.IsCoordinator()) return;
  while (true) {
    MpiMessage message;
    if (!session.Poll(0, &message)) {
      std::this_thread::sleep_for(kWorkerPoll);
      continue;
    }
    if (message.tag == kEnd) return;
    std::string result;
    try {
      result = run(message.data);
    } catch (const std::exception& error) {
      session.Send(0, kFailed, message.job_id, error.what());
      continue;
    }
    session.Send(0, kResult, message.job_id, result);
  }
}

}  // namespace colmap_ext
