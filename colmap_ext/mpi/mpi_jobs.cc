#include "colmap_ext/mpi/mpi_jobs.h"

#include <chrono>
#include <climits>
#include <cstdint>
#include <cstring>
#include <exception>
#include <future>
#include <iostream>
#include <stdexcept>
#include <thread>

#ifdef COLMAP_EXT_WITH_MPI
#include <mpi.h>
#endif

namespace colmap_ext {

#ifdef COLMAP_EXT_WITH_MPI
namespace {

enum Tag : int { kJob = 1, kResult = 2, kFailed = 3, kEnd = 4 };

// How long an idle loop sleeps between polls: rank 0 answers within a
// millisecond; the other ranks, idle while rank 0 retrieves or merges, take
// no noticeable CPU from it.
constexpr auto kCoordinatorPoll = std::chrono::milliseconds(1);
constexpr auto kWorkerPoll = std::chrono::milliseconds(5);

struct Message {
  int tag = 0, from = 0, job_id = 0;
  std::string data;
};

// A message is the job id (4 bytes) followed by the data.
void Send(const int rank, const int tag, const int job_id,
          const std::string& data) {
  std::string message(sizeof(int32_t), '\0');
  const int32_t id = job_id;
  std::memcpy(message.data(), &id, sizeof(id));
  message += data;
  if (message.size() > static_cast<size_t>(INT_MAX)) {
    throw std::runtime_error("a job result of " + std::to_string(data.size()) +
                             " bytes exceeds MPI's 2 GiB message limit; lower "
                             "the block size");
  }
  MPI_Send(message.data(), static_cast<int>(message.size()), MPI_BYTE, rank,
           tag, MPI_COMM_WORLD);
}

// Receives one waiting message from `source` (or any rank), if there is one.
bool Poll(const int source, Message* message) {
  int flag = 0;
  MPI_Status status;
  MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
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
}

}  // namespace
#endif

MpiJobScheduler::MpiJobScheduler(const MpiSession* session,
                                 MpiJobFunction local)
    : session_(session), local_(std::move(local)) {}

MpiJobScheduler::~MpiJobScheduler() {
#ifdef COLMAP_EXT_WITH_MPI
  if (!session_->IsDistributed()) return;
  for (int rank = 1; rank < session_->Size(); ++rank) {
    try {
      Send(rank, kEnd, 0, "");
    } catch (...) {
    }
  }
#endif
}

bool MpiJobScheduler::Run(const int num_jobs, const MpiJobMaker& make,
                          const MpiResultHandler& handle,
                          const StopCallback& stop) {
  const auto stopped = [&stop] { return stop && stop(); };
  stats_ = MpiJobStats();
  stats_.num_jobs = static_cast<size_t>(num_jobs);
  const auto start = std::chrono::steady_clock::now();
  // Times rank 0's own work (making jobs, handling results) into `busy`.
  const auto timed = [this](auto&& body) {
    const auto t0 = std::chrono::steady_clock::now();
    body();
    stats_.busy_seconds += std::chrono::duration<double>(
                               std::chrono::steady_clock::now() - t0)
                               .count();
  };
  const auto finish = [this, start] {
    stats_.seconds = std::chrono::duration<double>(
                         std::chrono::steady_clock::now() - start)
                         .count();
  };
  if (!session_->IsDistributed()) {
    for (int job = 0; job < num_jobs; ++job) {
      if (stopped()) return false;
      handle(job, local_(make(job, 0)), 0);
    }
    finish();
    return true;
  }
#ifdef COLMAP_EXT_WITH_MPI
  // Every job handed out is finished and handled before returning, also on
  // failure: a rank's unreceived result would block it forever.
  std::exception_ptr failure;
  bool was_stopped = false;
  const auto record = [&failure](std::exception_ptr error) {
    if (!failure) failure = std::move(error);
  };
  int next = 0;
  const auto can_start = [&] {
    if (!was_stopped && stopped()) was_stopped = true;
    return next < num_jobs && !failure && !was_stopped;
  };
  std::vector<bool> busy(static_cast<size_t>(session_->Size()), false);
  std::future<std::string> local;
  int local_id = -1;
  int num_remote = 0;
  while (true) {
    bool active = false;
    for (int rank = 1; rank < session_->Size(); ++rank) {
      if (busy[rank] || !can_start()) continue;
      try {
        std::string data;
        timed([&] { data = make(next, rank); });
        stats_.bytes_sent += data.size();
        Send(rank, kJob, next, data);
      } catch (...) {
        record(std::current_exception());
        continue;
      }
      ++next;
      busy[rank] = true;
      ++num_remote;
      active = true;
    }
    if (!local.valid() && can_start()) {
      try {
        std::string data;
        timed([&] { data = make(next, 0); });
        local = std::async(std::launch::async, local_, std::move(data));
        local_id = next++;
      } catch (...) {
        record(std::current_exception());
      }
      active = true;
    }
    Message message;
    if (num_remote > 0 && Poll(MPI_ANY_SOURCE, &message)) {
      busy[message.from] = false;
      --num_remote;
      active = true;
      try {
        if (message.tag != kResult) {
          throw std::runtime_error("rank " + std::to_string(message.from) +
                                   ": " + message.data);
        }
        stats_.bytes_received += message.data.size();
        timed([&] { handle(message.job_id, message.data, message.from); });
      } catch (...) {
        record(std::current_exception());
      }
    }
    if (local.valid() && local.wait_for(std::chrono::seconds(0)) ==
                             std::future_status::ready) {
      active = true;
      try {
        const std::string result = local.get();
        timed([&] { handle(local_id, result, 0); });
      } catch (...) {
        record(std::current_exception());
      }
    }
    if (num_remote == 0 && !local.valid() && !can_start()) break;
    if (!active) std::this_thread::sleep_for(kCoordinatorPoll);
  }
  finish();
  if (failure && !was_stopped) std::rethrow_exception(failure);
  if (failure) {
    // Most likely the stop itself (a rank interrupted mid-job), but it may be
    // a real fault: say so rather than drop it; the run ends as stopped.
    try {
      std::rethrow_exception(failure);
    } catch (const std::exception& error) {
      std::cerr << "WARNING: a job failed while stopping: " << error.what()
                << std::endl;
    } catch (...) {
      std::cerr << "WARNING: a job failed while stopping" << std::endl;
    }
  }
  return !was_stopped;
#else
  return false;
#endif
}

void ServeMpiJobs(const MpiSession& session, const MpiJobFunction& run) {
#ifdef COLMAP_EXT_WITH_MPI
  if (!session.IsDistributed() || session.IsCoordinator()) return;
  while (true) {
    Message message;
    if (!Poll(0, &message)) {
      std::this_thread::sleep_for(kWorkerPoll);
      continue;
    }
    if (message.tag == kEnd) return;
    std::string result;
    try {
      result = run(message.data);
    } catch (const std::exception& error) {
      Send(0, kFailed, message.job_id, error.what());
      continue;
    }
    Send(0, kResult, message.job_id, result);
  }
#else
  (void)session;
  (void)run;
#endif
}

}  // namespace colmap_ext
