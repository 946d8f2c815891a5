#include "colmap_ext/mpi/mpi_jobs.h"

#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace colmap_ext {
namespace {

// Without a launcher (no mpirun) the session is one rank and the jobs run
// on the calling thread, in order (the MPI path: tests/mpi_distributed.sh).
TEST(MpiSession, WithoutLauncherIsOneRank) {
  const MpiSession session;
  EXPECT_EQ(session.Rank(), 0);
  EXPECT_EQ(session.Size(), 1);
  EXPECT_FALSE(session.IsDistributed());
  EXPECT_TRUE(session.IsCoordinator());
  EXPECT_EQ(session.ThreadsPerRank(3), 3);
  EXPECT_GE(session.ThreadsPerRank(-1), 1);
}

TEST(MpiJobScheduler, OneRankRunsEveryJobInOrder) {
  const MpiSession session;
  MpiJobScheduler scheduler(&session, [](const std::string& data) {
    return data + "!";
  });
  std::vector<std::string> results;
  const bool finished = scheduler.Run(
      3, [](int job, int rank) { return std::to_string(job) + "@" + std::to_string(rank); },
      [&](int job, const std::string& result, int rank) {
        results.push_back(std::to_string(job) + ":" + result + ":" + std::to_string(rank));
      },
      nullptr);
  EXPECT_TRUE(finished);
  EXPECT_EQ(results, (std::vector<std::string>{"0:0@0!:0", "1:1@0!:0", "2:2@0!:0"}));
  EXPECT_EQ(scheduler.Stats().num_jobs, 3u);
}

TEST(MpiJobScheduler, StopsBetweenJobs) {
  const MpiSession session;
  MpiJobScheduler scheduler(&session, [](const std::string& data) { return data; });
  int handled = 0;
  const bool finished = scheduler.Run(
      5, [](int, int) { return std::string(); },
      [&](int, const std::string&, int) { ++handled; }, [&] { return handled == 2; });
  EXPECT_FALSE(finished);
  EXPECT_EQ(handled, 2);
}

TEST(MpiJobScheduler, AFailingJobIsAnError) {
  const MpiSession session;
  MpiJobScheduler scheduler(&session, [](const std::string& data) -> std::string {
    if (data == "1") throw std::runtime_error("job 1 failed");
    return data;
  });
  int handled = 0;
  EXPECT_THROW(scheduler.Run(
                   3, [](int job, int) { return std::to_string(job); },
                   [&](int, const std::string&, int) { ++handled; }, nullptr),
               std::runtime_error);
  EXPECT_EQ(handled, 1);
}

}  // namespace
}  // namespace colmap_ext
