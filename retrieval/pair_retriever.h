// Match-pair retrieval of the paper (Sec. III.B-III.C, Algorithm 1 lines
// 3-6): codebook -> VLAD -> graph index -> adaptive selection. Each stage is
// a named method; Run() only strings them together.
#pragma once

#include <functional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "common/stop.h"
#include "retrieval/codebook.h"
#include "retrieval/feature_source.h"
#include "retrieval/global_index.h"
#include "retrieval/types.h"
#include "retrieval/pair_selection.h"
#include "retrieval/pca_projection.h"
#include "retrieval/position_priors.h"
#include "util/timer.h"

namespace colmap_ext {
namespace retrieval {

struct PairRetrieverOptions {
  // Fraction p of the images, chosen at random (seeded), whose features train
  // the codebook (paper: 20 %). Range (0, 1].
  double codebook_image_fraction = 0.2;
  // Largest-scale features h per training image (paper: 1,500), > 0.
  int codebook_features_per_image = 1500;
  // Largest-scale features aggregated into each VLAD (paper: 8,192), > 0.
  int max_num_features = 8192;
  // Survey size (images) up to which pca.dim -1 means the raw VLAD; above
  // it, a plain PCA to 1,024 dimensions (docs/design.md), > 0.
  int auto_max_raw_images = 2000;
  // Survey size (images) up to which index.type kAuto means exact search,
  // HNSW above: for the 300 neighbours an image, exact search is the faster
  // at every size measured, up to 50,000 images (docs/design.md), > 0.
  int auto_max_exact_images = 100000;
  // Worker threads for VLAD aggregation; <= 0 uses all cores.
  int num_threads = -1;

  // codebook.seed also seeds the training-image sample and the PCA sample.
  CodebookOptions codebook;
  // PCA reduction of the VLADs before indexing, each result L2-normalised
  // again (whitened only if pca.eigen_power < 0): pca.dim 0 keeps
  // the raw VLAD (paper), > 0 reduces to that many dimensions, -1 (default)
  // chooses by auto_max_raw_images.
  PcaOptions pca{-1};
  // index.type kHnsw (paper), kExact, or kAuto (default): exact search up
  // to auto_max_exact_images images, HNSW above (measured; docs/design.md).
  GlobalIndexOptions index{IndexType::kAuto};
  PairSelectionOptions selection;
  // Position priors gating the ranked neighbours (SetPositionPriors; not in
  // the paper, whose method is priors.use kOff).
  PriorOptions priors;

  [[nodiscard]] bool Check() const;
};

struct RetrievalTimings {
  double codebook_seconds = 0;
  double vlad_seconds = 0;  // includes reading the descriptors
  double read_seconds = 0;  // descriptor reads within codebook + vlad
  double index_seconds = 0;
  double search_seconds = 0;
};

// The two stages of a large survey's retrieval that take minutes.
enum class RetrievalStage {
  kGlobalDescriptors,  // reported as each image's VLAD is done
  kSearch,             // reported after each batch of nearest-neighbour queries
};
// Called on the calling thread: `done` of `total` images (or queries) after
// `seconds` of that stage.
using RetrievalProgress = std::function<void(RetrievalStage stage, int done,
                                             int total, double seconds)>;

class PairRetriever {
 public:
  // `stop`, if set, is polled between images; when it returns true the
  // retrieval throws Stopped (common/stop.h).
  PairRetriever(const PairRetrieverOptions& options, FeatureSource* source,
                StopCallback stop = nullptr);

  // Uses this codebook instead of training one.
  void SetCodebook(Codebook codebook);
  // Reports the progress of the global descriptors and of the search.
  void SetProgress(RetrievalProgress progress) {
    progress_ = std::move(progress);
  }
  const Codebook& GetCodebook() const { return codebook_; }

  // One prior per image of the source (an empty vector: none), used as
  // options.priors says; the gate is built here, before Run().
  void SetPositionPriors(std::vector<PositionPrior> priors);
  // How the priors are used (after SetPositionPriors); nullptr without
  // priors or with priors.use kOff.
  const PriorGateSummary* PriorSummary() const {
    return gate_ ? &gate_->Summary() : nullptr;
  }

  // The whole retrieval, its stages in order. Throws std::invalid_argument
  // for unusable input.
  ImageIndexPairs Run();

  // Index and PCA options after resolving kAuto / -1 for this survey.
  GlobalIndexOptions EffectiveIndexOptions() const;
  PcaOptions EffectivePcaOptions() const;

  const RetrievalTimings& Timings() const { return timings_; }
  const FloatMatrix& GlobalDescriptors() const { return descriptors_; }
  // After Run(): the `count` images most similar to `image` by VLAD (best
  // first; fewer when fewer were searched), not gated by the priors.
  std::vector<int> RankedNeighbors(int image, int count) const;
  // Neighbours kept per image, after SelectPairs().
  const std::vector<int>& NumPairsPerImage() const { return num_kept_; }

  // The paper's Fig. 5 for a few images (for the quality report): ranked
  // similarities (Eq. 4), the fitted power law (Eq. 3), the adaptive cut and
  // the pairs finally kept (after the prior gate, if any).
  struct SimilarityCurve {
    int image = 0;
    std::vector<double> scores;
    PowerLaw fit;
    int cut = 0;
    int kept = 0;
  };
  // For up to kNumSampleCurves images spread over the survey, after Run().
  static constexpr int kNumSampleCurves = 4;
  const std::vector<SimilarityCurve>& SampleCurves() const { return curves_; }

 private:
  // The stages of Run(), in this order (each needs the one before).
  void TrainCodebook();
  void ComputeGlobalDescriptors();
  void BuildIndex();
  void SearchNeighbors();
  ImageIndexPairs SelectPairs();
  // The neighbours of `query` that become pairs, from its ranked
  // `neighbors`: the selection (paper), through the prior gate if any.
  std::vector<int> ChooseNeighbors(int query,
                                   const std::vector<Neighbor>& neighbors) const;

  std::vector<int> SampleImages(int count) const;
  FloatMatrix ReadTopScale(int index, int max_num_features);
  // VLADs of `images`, one row each, projected by `pca` when given.
  FloatMatrix ComputeVlads(const std::vector<int>& images,
                           const PcaProjection* pca);
  FloatMatrix ComputeRawVlads(const std::vector<int>& images);
  void CheckStop() const;
  void ReportDescriptorDone();
  // The index's per-batch callback for the search: polls the stop callback
  // and reports `done` of `total` queries, counted from `first_done`, at
  // `timer`'s time (the search's; it must outlive the callback).
  SearchProgress SearchProgressOf(int first_done, int total,
                                  const colmap::Timer& timer) const;

  const PairRetrieverOptions options_;
  FeatureSource* source_;
  StopCallback stop_;
  RetrievalProgress progress_;
  // Global descriptors done so far, for progress_.
  int num_descriptors_done_ = 0;
  // The global descriptors' stage clock (timings_ and progress_).
  colmap::Timer descriptor_timer_;
  Codebook codebook_;
  FloatMatrix descriptors_;
  std::unique_ptr<GlobalIndex> index_;
  std::unique_ptr<PriorGate> gate_;
  // Each image's ranked neighbours (SearchNeighbors), kept for the top-up.
  std::vector<std::vector<Neighbor>> neighbors_;
  std::vector<int> num_kept_;
  std::vector<SimilarityCurve> curves_;
  RetrievalTimings timings_;
};

}  // namespace retrieval
}  // namespace colmap_ext
