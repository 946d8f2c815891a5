#include "retrieval/pair_retriever.h"

#include <omp.h>

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <deque>
#include <future>
#include <memory>
#include <numeric>
#include <random>
#include <set>

#include "retrieval/vlad.h"
#include "util/logging.h"
#include "util/threading.h"
#include "util/timer.h"

namespace colmap_ext {
namespace retrieval {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;
namespace {

// PCA output dimension of the "auto" preset for large surveys: at 10,000-
// 20,000 generated images 256 gave precision 0.84-0.87 and 1,024 0.95-0.98
// (raw VLADs 1.00), for 7-17 % more time (docs/design.md).
constexpr int kAutoPcaDim = 1024;
// Raw VLADs held at a time before their PCA projection (32 MiB at 256 words
// x 128 dimensions).
constexpr size_t kProjectionBatch = 256;

}  // namespace

bool PairRetrieverOptions::Check() const {
  CHECK_OPTION_GT(codebook_image_fraction, 0.0);
  CHECK_OPTION_LE(codebook_image_fraction, 1.0);
  CHECK_OPTION_GT(codebook_features_per_image, 0);
  CHECK_OPTION_GT(max_num_features, 0);
  CHECK_OPTION_GE(pca.dim, -1);
  CHECK_OPTION_GT(auto_max_raw_images, 0);
  CHECK_OPTION_GT(auto_max_exact_images, 0);
  CHECK_OPTION_GE(index.hnsw_ef_search, selection.num_neighbors);
  PcaOptions resolved_pca = pca;
  resolved_pca.dim = std::max(pca.dim, 0);
  return codebook.Check() && resolved_pca.Check() && index.Check() &&
         selection.Check() && priors.Check();
}

PairRetriever::PairRetriever(const PairRetrieverOptions& options,
                             FeatureSource* source, StopCallback stop)
    : options_(options), source_(source), stop_(std::move(stop)) {
  CHECK(options_.Check());
  CHECK_NOTNULL(source_);
}

void PairRetriever::SetCodebook(Codebook codebook) {
  codebook_ = std::move(codebook);
}

void PairRetriever::SetPositionPriors(std::vector<PositionPrior> priors) {
  if (!priors.empty() &&
      priors.size() != static_cast<size_t>(source_->NumImages())) {
    throw std::invalid_argument(
        std::to_string(priors.size()) + " position priors for " +
        std::to_string(source_->NumImages()) + " images");
  }
  gate_.reset();
  if (!priors.empty() && options_.priors.use != PriorUse::kOff) {
    gate_ = std::make_unique<PriorGate>(options_.priors, priors);
  }
}

ImageIndexPairs PairRetriever::Run() {
  if (source_->NumImages() < 2) {
    throw std::invalid_argument(
        "retrieval needs at least 2 images with features, the database has " +
        std::to_string(source_->NumImages()));
  }
  if (codebook_.NumWords() == 0) {
    TrainCodebook();
  }
  ComputeGlobalDescriptors();
  BuildIndex();
  SearchNeighbors();
  return SelectPairs();
}

void PairRetriever::CheckStop() const { ThrowIfStopped(stop_); }

void PairRetriever::ReportDescriptorDone() {
  ++num_descriptors_done_;
  if (progress_) {
    progress_(RetrievalStage::kGlobalDescriptors, num_descriptors_done_,
              source_->NumImages(), descriptor_timer_.ElapsedSeconds());
  }
}

SearchProgress PairRetriever::SearchProgressOf(
    const int first_done, const int total, const colmap::Timer& timer) const {
  return [this, first_done, total, &timer](const int done) {
    CheckStop();
    if (progress_) {
      progress_(RetrievalStage::kSearch, first_done + done, total,
                timer.ElapsedSeconds());
    }
  };
}

std::vector<int> PairRetriever::SampleImages(const int count) const {
  std::vector<int> images(source_->NumImages());
  std::iota(images.begin(), images.end(), 0);
  std::mt19937 rng(options_.codebook.seed);
  std::shuffle(images.begin(), images.end(), rng);
  images.resize(std::min<size_t>(count, images.size()));
  std::sort(images.begin(), images.end());
  return images;
}

FloatMatrix PairRetriever::ReadTopScale(const int index,
                                        const int max_num_features) {
  CheckStop();
  colmap::Timer timer;
  timer.Start();
  FloatMatrix descriptors =
      source_->ReadTopScaleDescriptors(index, max_num_features);
  timings_.read_seconds += timer.ElapsedSeconds();
  return descriptors;
}

void PairRetriever::TrainCodebook() {
  colmap::Timer timer;
  timer.Start();
  const int num_images = source_->NumImages();
  const int num_train = std::max(
      1, static_cast<int>(std::ceil(options_.codebook_image_fraction *
                                    num_images)));
  // k-means uses at most max_points_per_word descriptors per word (faiss
  // subsamples the rest), so each training image contributes its share of
  // that many at random: the same sample in distribution, without holding
  // p * N * h descriptors (3 GB at 20,000 images) in memory.
  const int64_t max_points = static_cast<int64_t>(options_.codebook.num_words) *
                             options_.codebook.max_points_per_word;
  const int per_image = static_cast<int>(std::min<int64_t>(
      options_.codebook_features_per_image,
      (max_points + num_train - 1) / num_train));
  std::mt19937 rng(options_.codebook.seed);
  FloatMatrix training;
  Eigen::Index row = 0;
  for (const int image : SampleImages(num_train)) {
    FloatMatrix features =
        ReadTopScale(image, options_.codebook_features_per_image);
    if (training.size() == 0) {
      training.resize(static_cast<Eigen::Index>(num_train) * per_image,
                      features.cols());
    }
    std::vector<int> rows(features.rows());
    std::iota(rows.begin(), rows.end(), 0);
    if (rows.size() > static_cast<size_t>(per_image)) {
      std::shuffle(rows.begin(), rows.end(), rng);
      rows.resize(per_image);
    }
    for (const int r : rows) training.row(row++) = features.row(r);
  }
  training.conservativeResize(row, training.cols());
  codebook_ = Codebook::Train(options_.codebook, training);
  timings_.codebook_seconds = timer.ElapsedSeconds();
  LOG(INFO) << "Codebook: " << codebook_.NumWords() << " words from "
            << training.rows() << " descriptors of " << num_train
            << " images in " << timings_.codebook_seconds << " s";
}

FloatMatrix PairRetriever::ComputeVlads(const std::vector<int>& images,
                                        const PcaProjection* pca) {
  if (!pca) return ComputeRawVlads(images);
  // Projected in batches: one image at a time would stream the whole
  // projection matrix (32,768 x 256 floats) from memory per image, which
  // cost about as much as its VLAD at 5,000 images.
  FloatMatrix projected(images.size(), pca->OutputDimension());
  for (size_t begin = 0; begin < images.size(); begin += kProjectionBatch) {
    const size_t end = std::min(images.size(), begin + kProjectionBatch);
    const std::vector<int> batch(images.begin() + begin, images.begin() + end);
    projected.middleRows(begin, end - begin) = pca->Apply(ComputeRawVlads(batch));
  }
  return projected;
}

FloatMatrix PairRetriever::ComputeRawVlads(const std::vector<int>& images) {
  FloatMatrix vlads(images.size(), codebook_.NumWords() * codebook_.Dimension());
  const int num_threads = colmap::GetEffectiveNumThreads(options_.num_threads);
  colmap::ThreadPool pool(num_threads);
  // Bounded look-ahead: the reader stays at most this many images ahead of
  // the workers, which bounds the descriptors held in memory.
  const size_t max_in_flight = 2 * static_cast<size_t>(num_threads);
  std::deque<std::future<void>> in_flight;
  for (size_t i = 0; i < images.size(); ++i) {
    auto descriptors = std::make_shared<FloatMatrix>(
        ReadTopScale(images[i], options_.max_num_features));
    in_flight.push_back(pool.AddTask([this, i, descriptors, &vlads]() {
      // One image per worker; BLAS must not spawn more threads.
      omp_set_num_threads(1);
      vlads.row(i) = ComputeVlad(codebook_, *descriptors).transpose();
    }));
    while (in_flight.size() >= max_in_flight) {
      in_flight.front().get();
      in_flight.pop_front();
      ReportDescriptorDone();
    }
  }
  for (auto& f : in_flight) {
    f.get();
    ReportDescriptorDone();
  }
  return vlads;
}

PcaOptions PairRetriever::EffectivePcaOptions() const {
  PcaOptions pca = options_.pca;
  if (pca.dim < 0) {
    const bool small = source_->NumImages() <= options_.auto_max_raw_images;
    pca.dim = small ? 0 : kAutoPcaDim;
  }
  return pca;
}

GlobalIndexOptions PairRetriever::EffectiveIndexOptions() const {
  GlobalIndexOptions index = options_.index;
  if (index.type == IndexType::kAuto) {
    const bool small = source_->NumImages() <= options_.auto_max_exact_images;
    index.type = small ? IndexType::kExact : IndexType::kHnsw;
  }
  return index;
}

void PairRetriever::ComputeGlobalDescriptors() {
  colmap::Timer& timer = descriptor_timer_;
  timer.Start();
  num_descriptors_done_ = 0;
  const int num_images = source_->NumImages();
  const PcaOptions pca_options = EffectivePcaOptions();
  if (!pca_options.Enabled()) {
    std::vector<int> all(num_images);
    std::iota(all.begin(), all.end(), 0);
    descriptors_ = ComputeVlads(all, nullptr);
  } else {
    // Learn the projection on a sample, then project everything; the
    // sample's VLADs are not computed twice.
    const std::vector<int> sample =
        SampleImages(pca_options.max_training_vectors);
    const FloatMatrix raw_sample = ComputeVlads(sample, nullptr);
    const double sample_seconds = timer.ElapsedSeconds();
    const PcaProjection pca = PcaProjection::Train(pca_options, raw_sample);
    LOG(INFO) << "PCA: " << raw_sample.cols() << " -> " << pca.OutputDimension()
              << " dimensions, learnt from " << raw_sample.rows()
              << " VLADs (computed in " << sample_seconds << " s) in "
              << timer.ElapsedSeconds() - sample_seconds << " s";
    const FloatMatrix projected_sample = pca.Apply(raw_sample);
    std::vector<char> in_sample(num_images, 0);
    for (const int image : sample) in_sample[image] = 1;
    std::vector<int> rest;
    for (int image = 0; image < num_images; ++image) {
      if (!in_sample[image]) rest.push_back(image);
    }
    descriptors_.resize(num_images, pca.OutputDimension());
    for (size_t i = 0; i < sample.size(); ++i) {
      descriptors_.row(sample[i]) = projected_sample.row(i);
    }
    const FloatMatrix projected_rest = ComputeVlads(rest, &pca);
    for (size_t i = 0; i < rest.size(); ++i) {
      descriptors_.row(rest[i]) = projected_rest.row(i);
    }
    // Back to unit length, as the raw VLADs are (Jegou & Chum 2012): the
    // projection keeps a varying share of each VLAD's norm, and without this
    // the distances rank by that share as much as by appearance (5,000
    // generated images: precision 0.82 -> 0.92-0.95; docs/design.md).
    // Eigen's normalize() leaves a zero row as it is.
    for (Eigen::Index i = 0; i < descriptors_.rows(); ++i) {
      descriptors_.row(i).normalize();
    }
  }
  timings_.vlad_seconds = timer.ElapsedSeconds();
  LOG(INFO) << "VLAD: " << num_images << " descriptors of dimension "
            << descriptors_.cols() << " in " << timings_.vlad_seconds << " s";
}

void PairRetriever::BuildIndex() {
  colmap::Timer timer;
  timer.Start();
  const GlobalIndexOptions index_options = EffectiveIndexOptions();
  index_ = GlobalIndex::Create(index_options);
  index_->Build(descriptors_);
  timings_.index_seconds = timer.ElapsedSeconds();
  LOG(INFO) << "Index: "
            << (index_options.type == IndexType::kExact ? "exact" : "hnsw")
            << " over "
            << descriptors_.rows() << " vectors in " << timings_.index_seconds
            << " s";
}

std::vector<int> PairRetriever::ChooseNeighbors(
    const int query, const std::vector<Neighbor>& neighbors) const {
  const int cut = NumPairsToKeep(options_.selection, neighbors);
  if (gate_ && options_.selection.mode == SelectionMode::kAdaptive) {
    return gate_->Choose(query, neighbors, cut);
  }
  // Fixed: the first `cut` (fixed_num_neighbors) that the priors do not
  // veto.
  std::vector<int> ids;
  for (const Neighbor& n : neighbors) {
    if (static_cast<int>(ids.size()) == cut) break;
    if (!gate_ || !gate_->Vetoed(query, n.id)) ids.push_back(n.id);
  }
  return ids;
}

std::vector<int> PairRetriever::RankedNeighbors(const int image,
                                                const int count) const {
  CHECK_GE(image, 0);
  CHECK_LT(static_cast<size_t>(image), neighbors_.size());
  const std::vector<Neighbor>& ranked = neighbors_[image];
  std::vector<int> ids;
  for (int k = 0; k < std::min(count, static_cast<int>(ranked.size())); ++k) {
    ids.push_back(ranked[k].id);
  }
  return ids;
}

void PairRetriever::SearchNeighbors() {
  colmap::Timer timer;
  timer.Start();
  const int num_queries = static_cast<int>(descriptors_.rows());
  neighbors_ = index_->SearchAll(options_.selection.num_neighbors,
                                 SearchProgressOf(0, num_queries, timer));
  timings_.search_seconds = timer.ElapsedSeconds();
}

ImageIndexPairs PairRetriever::SelectPairs() {
  colmap::Timer timer;
  timer.Start();
  const std::vector<std::vector<Neighbor>>& neighbors = neighbors_;
  std::set<std::pair<int, int>> pairs;
  num_kept_.assign(neighbors.size(), 0);
  for (size_t query = 0; query < neighbors.size(); ++query) {
    const int a = static_cast<int>(query);
    const std::vector<int> chosen = ChooseNeighbors(a, neighbors[query]);
    num_kept_[query] = static_cast<int>(chosen.size());
    for (const int b : chosen) pairs.emplace(std::min(a, b), std::max(a, b));
  }
  curves_.clear();
  const size_t n = neighbors.size();
  const size_t num_curves = std::min<size_t>(kNumSampleCurves, n);
  for (size_t k = 0; k < num_curves; ++k) {
    const size_t query = num_curves == 1 ? 0 : k * (n - 1) / (num_curves - 1);
    SimilarityCurve curve;
    curve.image = static_cast<int>(query);
    curve.scores = DistancesToSimilarities(neighbors[query]);
    curve.fit = FitPowerLaw(curve.scores);
    curve.cut = NumPairsToKeep(options_.selection, neighbors[query]);
    curve.kept = num_kept_[query];
    curves_.push_back(std::move(curve));
  }
  timings_.search_seconds += timer.ElapsedSeconds();
  return ImageIndexPairs(pairs.begin(), pairs.end());
}

}  // namespace retrieval
}  // namespace colmap_ext
