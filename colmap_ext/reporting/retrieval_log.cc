#include "colmap_ext/reporting/retrieval_log.h"

#include <algorithm>
#include <array>
#include <iostream>
#include <memory>

#include "common/progress.h"
#include "util/misc.h"

namespace colmap_ext {

retrieval::RetrievalProgress RetrievalProgressLines() {
  // One throttle per stage: each has its own clock.
  auto throttles = std::make_shared<std::array<LineThrottle, 2>>();
  return [throttles](const retrieval::RetrievalStage stage, const int done,
                     const int total, const double seconds) {
    const bool search = stage == retrieval::RetrievalStage::kSearch;
    if (done < total && (*throttles)[search ? 1 : 0].Due(seconds)) {
      std::cout << (search ? "Nearest-neighbour search [" : "Global descriptors [")
                << done << "/" << total << (search ? " queries]: " : " images]: ")
                << ProgressText(done, total, seconds) << std::endl;
    }
  };
}

void ReportPriors(const VladHnswMatchingOptions& options,
                  const retrieval::PriorGateSummary* summary) {
  if (options.retrieval.priors.use == retrieval::PriorUse::kOff || !summary) {
    return;
  }
  const int without = summary->num_images - summary->num_usable;
  if (!summary->active && 2 * summary->num_usable >= summary->num_images &&
      summary->median_spacing <= 0) {
    std::cout << "Priors: the " << summary->num_usable
              << " usable position priors lie at fewer than 3 distinct "
                 "positions, too few to measure the survey's spacing: pairs "
                 "from VLAD alone"
              << std::endl;
    return;
  }
  if (!summary->active) {
    std::cout << "Priors: " << summary->num_usable << " of "
              << summary->num_images
              << " images have a usable position prior, fewer than half: "
                 "pairs from VLAD alone (use_priors on would gate those that "
                 "have one)"
              << std::endl;
    return;
  }
  if (summary->num_usable == summary->num_rig) {
    std::cout << colmap::StringPrintf(
                     "Priors: none of the %d images is gated (median spacing "
                     "%.2f m)",
                     summary->num_images, summary->median_spacing)
              << std::endl;
  } else {
    std::cout << colmap::StringPrintf(
                     "Priors: %d of %d images gated by their position prior "
                     "(median spacing %.2f m): VLAD's pairs beyond %.0f local "
                     "spacings vetoed",
                     summary->num_usable - summary->num_rig,
                     summary->num_images, summary->median_spacing,
                     summary->veto_spacings)
              << std::endl;
  }
  if (summary->num_rig > 0) {
    std::cout << "Priors: " << summary->num_rig
              << " images share their position with others (rig cameras): "
                 "paired by VLAD alone, their ground lies away from the "
                 "position"
              << std::endl;
  }
  if (without > 0) {
    std::cerr << "WARNING: " << without
              << " image(s) without a usable position prior are paired by "
                 "VLAD alone: "
              << summary->num_missing << " without one, " << summary->num_shared
              << " at a position shared by more than "
              << options.retrieval.priors.max_images_per_position
              << " images (a placeholder), " << summary->num_outliers
              << " far from all others" << std::endl;
  }
}

void PrintRetrievalSummary(const MatcherSummary& s, const int word_dimension) {
  if (s.pca) {
    std::cout << colmap::StringPrintf(
                     "Global descriptors: PCA of the %d-D VLADs to %d dimensions, "
                     "%s search",
                     static_cast<int>(s.num_codebook_words) * word_dimension,
                     s.descriptor_dimension, s.index.c_str())
              << std::endl;
  } else {
    std::cout << colmap::StringPrintf("Global descriptors: %d-D VLADs, %s search",
                                      s.descriptor_dimension, s.index.c_str())
              << std::endl;
  }
  const auto& t = s.retrieval_seconds;
  const auto& kept = s.pairs_per_image;
  const int n = static_cast<int>(kept.size());
  const auto [min_it, max_it] = std::minmax_element(kept.begin(), kept.end());
  std::cout << colmap::StringPrintf(
                   "Retrieval: %d images, %d pairs, %.1f pairs per image "
                   "(retrieved per image: min %d, max %d)\n"
                   "Elapsed: read %.3fs (within codebook and VLAD), codebook "
                   "%.3fs, VLAD %.3fs, index %.3fs, retrieval %.3fs",
                   n, static_cast<int>(s.num_retrieved_pairs),
                   n > 0 ? 2.0 * s.num_retrieved_pairs / n : 0.0, n ? *min_it : 0,
                   n ? *max_it : 0, t.read_seconds, t.codebook_seconds,
                   t.vlad_seconds, t.index_seconds, t.search_seconds)
            << std::endl;
}

}  // namespace colmap_ext
