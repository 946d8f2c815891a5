#include "retrieval/pair_retriever.h"

#include <algorithm>
#include <random>
#include <set>

#include <gtest/gtest.h>

namespace colmap_ext {
namespace retrieval {
namespace {

// A strip of images along a line of world points: image i sees the points
// [i * step, i * step + window), each as a noisy copy of the point's random
// descriptor. Images closer than window / step overlap.
class StripSource : public FeatureSource {
 public:
  StripSource(int num_images, int step, int window, unsigned seed)
      : num_images_(num_images), step_(step), window_(window), rng_(seed) {
    std::uniform_real_distribution<float> uniform(0, 100);
    points_.resize((num_images - 1) * step + window, 32);
    for (Eigen::Index i = 0; i < points_.size(); ++i) {
      points_.data()[i] = uniform(rng_);
    }
  }
  int NumImages() const override { return num_images_; }
  FloatMatrix ReadTopScaleDescriptors(int index, int max_num) override {
    ++reads_;
    std::normal_distribution<float> noise(0, 3);
    const int n = std::min(window_, max_num);
    FloatMatrix d(n, points_.cols());
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c < d.cols(); ++c) {
        d(r, c) = points_(index * step_ + r, c) + noise(rng_);
      }
    }
    return d;
  }
  double SharedFraction(int a, int b) const {
    return std::max(0.0, 1.0 - static_cast<double>(std::abs(a - b)) * step_ / window_);
  }
  int reads_ = 0;

 private:
  int num_images_, step_, window_;
  std::mt19937 rng_;
  FloatMatrix points_;
};

PairRetrieverOptions SmallOptions() {
  PairRetrieverOptions options;
  options.codebook.num_words = 16;
  options.codebook_image_fraction = 0.5;
  options.codebook_features_per_image = 200;
  options.num_threads = 2;
  // Fixed here so that the tests do not follow the tuned default.
  options.selection.std_multiplier = 1.0;
  return options;
}

// Precision against any overlap; recall of the pairs that share >= 50 % of
// their points (the weakly overlapping ones need not all be found).
void ExpectGoodPairs(const StripSource& source, const ImageIndexPairs& pairs,
                     double min_precision = 0.9) {
  int strong_pairs = 0, found_strong = 0, found_true = 0;
  for (int a = 0; a < source.NumImages(); ++a) {
    for (int b = a + 1; b < source.NumImages(); ++b) {
      strong_pairs += source.SharedFraction(a, b) >= 0.5;
    }
  }
  for (const auto& p : pairs) {
    EXPECT_LT(p.first, p.second);
    found_true += source.SharedFraction(p.first, p.second) > 0;
    found_strong += source.SharedFraction(p.first, p.second) >= 0.5;
  }
  ASSERT_FALSE(pairs.empty());
  EXPECT_GE(static_cast<double>(found_true) / pairs.size(), min_precision);
  EXPECT_GE(static_cast<double>(found_strong) / strong_pairs, 0.9);
}

TEST(PairRetriever, FindsOverlappingImagesWithEveryIndex) {
  for (const IndexType type : {IndexType::kAuto, IndexType::kHnsw, IndexType::kExact}) {
    StripSource source(40, 40, 200, 1);
    PairRetrieverOptions options = SmallOptions();
    options.index.type = type;
    options.pca.dim = 0;
    PairRetriever retriever(options, &source);
    const ImageIndexPairs pairs = retriever.Run();
    ExpectGoodPairs(source, pairs);
    EXPECT_EQ(retriever.GlobalDescriptors().cols(), 16 * 32);
    const std::set<std::pair<int, int>> unique(pairs.begin(), pairs.end());
    EXPECT_EQ(unique.size(), pairs.size());
  }
}

TEST(PairRetriever, PcaReducedHnsw) {
  StripSource source(60, 40, 200, 2);
  PairRetrieverOptions options = SmallOptions();
  options.index.type = IndexType::kHnsw;
  options.pca.dim = 32;
  options.pca.eigen_power = 0;
  PairRetriever retriever(options, &source);
  ExpectGoodPairs(source, retriever.Run());
  EXPECT_EQ(retriever.GlobalDescriptors().cols(), 32);
}

TEST(PairRetriever, AutoChoosesPcaAndIndexBySurveySize) {
  StripSource source(400, 40, 200, 7);
  PairRetrieverOptions options = SmallOptions();
  options.codebook_image_fraction = 0.1;
  options.auto_max_raw_images = 100;
  PairRetriever retriever(options, &source);
  EXPECT_EQ(retriever.EffectivePcaOptions().dim, 1024);
  EXPECT_EQ(retriever.EffectiveIndexOptions().type, IndexType::kExact);
  ExpectGoodPairs(source, retriever.Run());
  // A plain projection (not whitened), capped below the 400 training
  // vectors, each descriptor back at unit length as the raw VLADs are.
  const FloatMatrix& descriptors = retriever.GlobalDescriptors();
  EXPECT_EQ(descriptors.cols(), 399);
  for (Eigen::Index i = 0; i < descriptors.rows(); ++i) {
    EXPECT_NEAR(descriptors.row(i).norm(), 1.0f, 1e-5f) << "image " << i;
  }
  options.auto_max_exact_images = 100;
  PairRetriever large(options, &source);
  EXPECT_EQ(large.EffectiveIndexOptions().type, IndexType::kHnsw);
  options.auto_max_raw_images = 400;
  options.auto_max_exact_images = 400;
  PairRetriever small(options, &source);
  EXPECT_EQ(small.EffectiveIndexOptions().type, IndexType::kExact);
  EXPECT_EQ(small.EffectivePcaOptions().dim, 0);
}

// The global descriptors report each image once, in order, on the calling
// thread, with the stage's time; with a PCA too (its sample, then the rest).
// The search then reports its queries in batches, up to all of them.
TEST(PairRetriever, ReportsProgress) {
  StripSource source(120, 40, 200, 3);
  for (const int raw_up_to : {1000, 50}) {
    PairRetrieverOptions options = SmallOptions();
    options.auto_max_raw_images = raw_up_to;
    options.pca.max_training_vectors = 60;
    PairRetriever retriever(options, &source);
    std::vector<int> done;
    std::vector<int> searched;
    double last_seconds = 0;
    bool in_order = true;
    retriever.SetProgress([&](const RetrievalStage stage, const int d,
                              const int total, const double seconds) {
      EXPECT_EQ(total, 120);
      if (stage == RetrievalStage::kSearch) {
        EXPECT_EQ(done.size(), 120u) << "search before the descriptors";
        searched.push_back(d);
        return;
      }
      in_order = in_order && seconds >= last_seconds;
      last_seconds = seconds;
      done.push_back(d);
    });
    retriever.Run();
    ASSERT_EQ(done.size(), 120u) << "raw up to " << raw_up_to;
    for (int i = 0; i < 120; ++i) EXPECT_EQ(done[i], i + 1);
    EXPECT_TRUE(in_order);
    EXPECT_EQ(searched, std::vector<int>{120});
    EXPECT_EQ(retriever.EffectivePcaOptions().Enabled(), raw_up_to == 50);
  }
}

// A search of more than one batch (1,024 queries) reports each batch.
TEST(PairRetriever, ReportsSearchBatches) {
  StripSource source(1100, 1, 40, 4);
  PairRetrieverOptions options = SmallOptions();
  options.selection.num_neighbors = 5;
  options.selection.fixed_num_neighbors = 5;
  PairRetriever retriever(options, &source);
  std::vector<int> searched;
  retriever.SetProgress([&](const RetrievalStage stage, const int d,
                            const int total, double) {
    if (stage == RetrievalStage::kSearch) {
      EXPECT_EQ(total, 1100);
      searched.push_back(d);
    }
  });
  retriever.Run();
  EXPECT_EQ(searched, (std::vector<int>{1024, 1100}));
}

// A stop asked for once the search has begun interrupts the search itself
// (the stop callback is polled after each batch, not only between images).
TEST(PairRetriever, StopInterruptsSearch) {
  StripSource source(1100, 1, 40, 4);
  PairRetrieverOptions options = SmallOptions();
  options.selection.num_neighbors = 5;
  options.selection.fixed_num_neighbors = 5;
  bool descriptors_done = false;
  PairRetriever retriever(options, &source,
                          [&descriptors_done]() { return descriptors_done; });
  std::vector<int> searched;
  retriever.SetProgress([&](const RetrievalStage stage, const int d,
                            const int total, double) {
    if (stage == RetrievalStage::kSearch) {
      searched.push_back(d);
    } else if (d == total) {
      descriptors_done = true;  // nothing is polled before the search now
    }
  });
  EXPECT_THROW(retriever.Run(), Stopped);
  EXPECT_TRUE(descriptors_done);
  EXPECT_TRUE(searched.empty()) << "stopped after, not in, the first batch";
}

TEST(PairRetriever, FixedModeKeepsTopN) {
  StripSource source(20, 40, 200, 3);
  PairRetrieverOptions options = SmallOptions();
  options.selection.mode = SelectionMode::kFixed;
  options.selection.fixed_num_neighbors = 3;
  PairRetriever retriever(options, &source);
  retriever.Run();
  for (int kept : retriever.NumPairsPerImage()) EXPECT_EQ(kept, 3);
}

// The report's Fig. 5 curves: four images spread over the survey, each with
// its ranked similarities (1 first, never rising), the fit and the cut that
// decided its pairs.
TEST(PairRetriever, SamplesSimilarityCurves) {
  StripSource source(30, 40, 200, 4);
  PairRetriever retriever(SmallOptions(), &source);
  retriever.Run();
  const auto& curves = retriever.SampleCurves();
  ASSERT_EQ(curves.size(), 4u);
  EXPECT_EQ(curves.front().image, 0);
  EXPECT_EQ(curves.back().image, 29);
  for (const auto& curve : curves) {
    ASSERT_FALSE(curve.scores.empty());
    EXPECT_DOUBLE_EQ(curve.scores.front(), 1.0);
    EXPECT_TRUE(std::is_sorted(curve.scores.rbegin(), curve.scores.rend()));
    EXPECT_GT(curve.fit.a, 0);
    EXPECT_LT(curve.fit.b, 0);
    EXPECT_EQ(curve.kept, retriever.NumPairsPerImage()[curve.image]);
    EXPECT_EQ(curve.cut, curve.kept);  // no prior gate here
  }
}

TEST(PairRetriever, GivenCodebookSkipsTraining) {
  StripSource source(20, 40, 200, 4);
  PairRetrieverOptions options = SmallOptions();
  PairRetriever first(options, &source);
  first.Run();
  const int reads_with_training = source.reads_;
  StripSource again(20, 40, 200, 4);
  PairRetriever second(options, &again);
  second.SetCodebook(first.GetCodebook());
  second.Run();
  EXPECT_EQ(again.reads_, 20);
  EXPECT_GT(reads_with_training, 20);
}

// Priors that contradict the descriptors: the strip's first half 10 km from
// its second half. With priors no pair crosses; off (the paper), some do.
TEST(PairRetriever, PriorsVetoPairsTheyPlaceFarApart) {
  std::vector<PositionPrior> priors;
  for (int i = 0; i < 30; ++i) {
    priors.emplace_back(Eigen::Vector3d(20.0 * i + (i >= 15 ? 10000 : 0), 0, 100));
  }
  const auto crossing = [](const ImageIndexPairs& pairs) {
    return std::count_if(pairs.begin(), pairs.end(), [](const auto& p) {
      return (p.first < 15) != (p.second < 15);
    });
  };
  for (const PriorUse use : {PriorUse::kOff, PriorUse::kAuto}) {
    StripSource source(30, 40, 200, 11);
    PairRetrieverOptions options = SmallOptions();
    options.priors.use = use;
    PairRetriever retriever(options, &source);
    retriever.SetPositionPriors(priors);
    const ImageIndexPairs pairs = retriever.Run();
    if (use == PriorUse::kOff) {
      EXPECT_GT(crossing(pairs), 0);
      EXPECT_EQ(retriever.PriorSummary(), nullptr);
    } else {
      EXPECT_EQ(crossing(pairs), 0);
      ASSERT_NE(retriever.PriorSummary(), nullptr);
      EXPECT_TRUE(retriever.PriorSummary()->active);
      EXPECT_EQ(retriever.PriorSummary()->num_usable, 30);
    }
  }
  StripSource source(30, 40, 200, 11);
  PairRetriever retriever(SmallOptions(), &source);
  EXPECT_THROW(retriever.SetPositionPriors(std::vector<PositionPrior>(3)),
               std::invalid_argument);
}

// With priors, the adaptive cut keeps its pairs less the far ones: a strip
// whose VLADs also rank far stations keeps no pair beyond 30 local spacings
// (20 m each), and the adaptive cut's pairs are those it keeps without
// priors, less the far ones.
TEST(PairRetriever, PriorsVetoFarPairsAndAddNone) {
  std::vector<PositionPrior> priors;
  for (int i = 0; i < 60; ++i) priors.emplace_back(Eigen::Vector3d(20.0 * i, 0, 100));
  StripSource source(60, 40, 200, 11);
  PairRetrieverOptions options = SmallOptions();
  options.selection.mode = SelectionMode::kFixed;
  options.selection.fixed_num_neighbors = 59;  // every pair, vetoes aside
  PairRetriever retriever(options, &source);
  retriever.SetPositionPriors(priors);
  const ImageIndexPairs pairs = retriever.Run();
  ASSERT_FALSE(pairs.empty());
  for (const auto& [a, b] : pairs) EXPECT_LE(std::abs(a - b), 30) << a << " " << b;
  EXPECT_TRUE(std::count(pairs.begin(), pairs.end(), std::make_pair(0, 30)));
  options.selection.mode = SelectionMode::kAdaptive;
  options.selection.min_num_pairs = 1;
  StripSource same(60, 40, 200, 11);
  PairRetriever without(options, &same);
  ImageIndexPairs expected;
  for (const auto& [a, b] : without.Run()) {
    if (std::abs(a - b) <= 30) expected.emplace_back(a, b);
  }
  StripSource again(60, 40, 200, 11);
  PairRetriever adaptive(options, &again);
  adaptive.SetPositionPriors(priors);
  EXPECT_EQ(adaptive.Run(), expected);
}

TEST(PairRetriever, StopCallbackInterrupts) {
  StripSource source(20, 40, 200, 5);
  int polls = 0;
  PairRetriever retriever(SmallOptions(), &source,
                          [&polls]() { return ++polls > 5; });
  EXPECT_THROW(retriever.Run(), Stopped);
}

TEST(PairRetriever, TooFewImages) {
  StripSource source(1, 40, 200, 6);
  PairRetriever retriever(SmallOptions(), &source);
  EXPECT_THROW(retriever.Run(), std::invalid_argument);
}

TEST(PairRetrieverOptions, Check) {
  PairRetrieverOptions options;
  EXPECT_TRUE(options.Check());
  options.codebook_image_fraction = 0;
  EXPECT_FALSE(options.Check());
  options = PairRetrieverOptions();
  options.pca.dim = -2;
  EXPECT_FALSE(options.Check());
  options = PairRetrieverOptions();
  options.index.hnsw_ef_search = 100;  // < 300 neighbours
  EXPECT_FALSE(options.Check());
  options = PairRetrieverOptions();
  options.max_num_features = 0;
  EXPECT_FALSE(options.Check());
  options = PairRetrieverOptions();
  options.auto_max_raw_images = 0;
  EXPECT_FALSE(options.Check());
}

}  // namespace
}  // namespace retrieval
}  // namespace colmap_ext
