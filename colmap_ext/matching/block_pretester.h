// The geometric pretest (retrieval/pair_pretest.h) of candidate pairs of a
// survey database, before they are matched: on SiftMatching.num_threads
// threads, each image's pretest features read from the database once into a
// bounded cache. It only reads the database.
#pragma once

#include <memory>
#include <mutex>
#include <unordered_map>

#include "base/database.h"
#include "common/stop.h"
#include "feature/sift.h"
#include "retrieval/pair_pretest.h"
#include "retrieval/types.h"
#include "util/cache.h"
#include "util/threading.h"

namespace colmap_ext {

struct PretestFigures {
  size_t num_pairs = 0;   // candidates given
  size_t num_tested = 0;  // pretested (the rest were matched already)
  size_t num_passed = 0;  // passed or matched already
  bool interrupted = false;  // stopped (num_tested: at most); nothing passed
  double seconds = 0;
};

class BlockPretester {
 public:
  // The descriptor matching and max_error come from `sift_options`;
  // `cache_size` images' pretest features are kept, > 0. `stop` is polled
  // before each pair.
  BlockPretester(const colmap::SiftMatchingOptions& sift_options,
                const retrieval::PretestOptions& options, int cache_size,
                const colmap::Database* database, StopCallback stop);

  // Which pairs pass untested besides those matched already.
  enum class Untested {
    kNone,
    // Pairs whose two images have at most num_features features: their
    // pretest would match every feature, as their matching does.
    kWholeImages,
  };

  // The pairs of `pairs` that pass, in their order, and the figures;
  // `failed`, if given, gets the others, in their order. A pair whose
  // matches and two-view geometry are in the database already (an earlier,
  // interrupted run) passes untested: its matching is done; so do those
  // `untested` names. When `stop` fires, none pass, none fail and
  // figures->interrupted is set.
  retrieval::ImageIdPairs Filter(const retrieval::ImageIdPairs& pairs,
                                 PretestFigures* figures,
                                 Untested untested = Untested::kNone,
                                 retrieval::ImageIdPairs* failed = nullptr);

 private:
  std::shared_ptr<const retrieval::PretestFeatures> Get(colmap::image_t image_id);
  // Whether the image has at most num_features features (read once).
  bool Whole(colmap::image_t image_id);
  // The indices of the pairs to test, an image's pairs together; the others
  // (matched already, or whole images with kWholeImages) pass in `passes`.
  std::vector<size_t> PairsToTest(const retrieval::ImageIdPairs& pairs,
                                  Untested untested, std::vector<char>* passes);
  // Tests pairs[to_test[begin .. end)] on the pool, their verdicts into
  // `passes`; rethrows a task's failure.
  void TestChunk(const retrieval::ImageIdPairs& pairs,
                 const std::vector<size_t>& to_test, size_t begin, size_t end,
                 std::vector<char>* passes);

  const retrieval::DescriptorMatchingOptions matching_;
  const retrieval::PretestOptions options_;
  const colmap::Database* database_;
  const StopCallback stop_;
  std::mutex cache_mutex_;  // the cache and database reads
  colmap::LRUCache<colmap::image_t, std::shared_ptr<const retrieval::PretestFeatures>>
      cache_;
  colmap::ThreadPool pool_;
  std::unordered_map<colmap::image_t, bool> whole_;
};

}  // namespace colmap_ext
