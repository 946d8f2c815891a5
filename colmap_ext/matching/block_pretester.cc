#include "colmap_ext/matching/block_pretester.h"

#include <omp.h>

#include <future>
#include <unordered_set>

#include "colmap_ext/matching/exact_matcher.h"
#include "util/misc.h"
#include "util/timer.h"

namespace colmap_ext {

namespace {

retrieval::PretestOptions WithMaxError(retrieval::PretestOptions options,
                                       const double max_error) {
  options.max_error = max_error;
  return options;
}

}  // namespace

BlockPretester::BlockPretester(const colmap::SiftMatchingOptions& sift_options,
                             const retrieval::PretestOptions& options,
                             const int cache_size,
                             const colmap::Database* database,
                             StopCallback stop)
    : matching_(DescriptorOptions(sift_options)),
      options_(WithMaxError(options, sift_options.max_error)),
      database_(database),
      stop_(std::move(stop)),
      cache_(static_cast<size_t>(cache_size),
             [this](const colmap::image_t image_id) {
               return std::make_shared<const retrieval::PretestFeatures>(
                   retrieval::SelectPretestFeatures(
                       database_->ReadKeypoints(image_id),
                       database_->ReadDescriptors(image_id),
                       options_.num_features));
             }),
      pool_(colmap::GetEffectiveNumThreads(sift_options.num_threads)) {
  CHECK(options_.Check());
  CHECK_GT(cache_size, 0);
}

std::shared_ptr<const retrieval::PretestFeatures> BlockPretester::Get(
    const colmap::image_t image_id) {
  std::lock_guard<std::mutex> lock(cache_mutex_);
  return cache_.Get(image_id);
}

bool BlockPretester::Whole(const colmap::image_t image_id) {
  const auto it = whole_.find(image_id);
  if (it != whole_.end()) return it->second;
  const bool whole = database_->NumKeypointsForImage(image_id) <=
                     static_cast<size_t>(options_.num_features);
  whole_.emplace(image_id, whole);
  return whole;
}

std::vector<size_t> BlockPretester::PairsToTest(
    const retrieval::ImageIdPairs& pairs, const Untested untested,
    std::vector<char>* passes) {
  std::vector<size_t> to_test;
  for (size_t k = 0; k < pairs.size(); ++k) {
    const auto& [id1, id2] = pairs[k];
    if ((database_->ExistsMatches(id1, id2) &&
         database_->ExistsInlierMatches(id1, id2)) ||
        (untested == Untested::kWholeImages && Whole(id1) && Whole(id2))) {
      (*passes)[k] = 1;
    } else {
      to_test.push_back(k);
    }
  }
  // An image's pairs one after another, so its features stay cached.
  std::sort(to_test.begin(), to_test.end(), [&pairs](size_t a, size_t b) {
    return std::minmax(pairs[a].first, pairs[a].second) <
           std::minmax(pairs[b].first, pairs[b].second);
  });
  return to_test;
}

void BlockPretester::TestChunk(const retrieval::ImageIdPairs& pairs,
                              const std::vector<size_t>& to_test,
                              const size_t begin, const size_t end,
                              std::vector<char>* passes) {
  std::vector<std::future<void>> tasks;
  for (size_t t = begin; t < end; ++t) {
    const size_t k = to_test[t];
    tasks.push_back(pool_.AddTask([this, &pairs, passes, k] {
      // After a Ctrl-C the chunk's remaining pairs are skipped.
      if (stop_ && stop_()) return;
      // One pair per thread: BLAS must not start threads of its own.
      omp_set_num_threads(1);
      const auto& [id1, id2] = pairs[k];
      const colmap::image_pair_t pair_id =
          colmap::Database::ImagePairToPairId(id1, id2);
      const int inliers = retrieval::PretestInliers(
          matching_, options_, *Get(id1), *Get(id2),
          static_cast<unsigned>(pair_id ^ (pair_id >> 32)));
      (*passes)[k] = inliers >= options_.min_num_inliers ? 1 : 0;
    }));
  }
  // Every task ends before `passes` can go; then the first failure is
  // rethrown.
  for (auto& task : tasks) task.wait();
  for (auto& task : tasks) task.get();
}

retrieval::ImageIdPairs BlockPretester::Filter(const retrieval::ImageIdPairs& pairs,
                                              PretestFigures* figures,
                                              const Untested untested,
                                              retrieval::ImageIdPairs* failed) {
  colmap::Timer timer;
  timer.Start();
  *figures = PretestFigures();
  figures->num_pairs = pairs.size();
  const auto interrupted = [&](const size_t num_tested) {
    figures->num_tested = num_tested;
    figures->interrupted = true;
    figures->seconds = timer.ElapsedSeconds();
    return retrieval::ImageIdPairs();
  };
  // 1: passes untested, 0: to test; tests write their verdict here.
  std::vector<char> passes(pairs.size(), 0);
  const std::vector<size_t> to_test = PairsToTest(pairs, untested, &passes);
  // In chunks of tasks for the pool (Ctrl-C is polled before each pair too).
  // No progress lines: the caller's block line is the progress.
  constexpr size_t kChunk = 2000;
  for (size_t begin = 0; begin < to_test.size(); begin += kChunk) {
    if (stop_ && stop_()) return interrupted(begin);
    const size_t end = std::min(to_test.size(), begin + kChunk);
    TestChunk(pairs, to_test, begin, end, &passes);
    if (stop_ && stop_()) return interrupted(end);
  }
  retrieval::ImageIdPairs passed;
  for (size_t k = 0; k < pairs.size(); ++k) {
    if (passes[k]) {
      passed.push_back(pairs[k]);
    } else if (failed) {
      failed->push_back(pairs[k]);
    }
  }
  figures->num_tested = to_test.size();
  figures->num_passed = passed.size();
  figures->seconds = timer.ElapsedSeconds();
  return passed;
}

}  // namespace colmap_ext
