// The commands' machine-readable summaries (summary.json): the figures they
// log, in a stable form for scripts and tests. vlad_hnsw_matcher writes one
// when given --VladHnswMatching.summary_path; parallel_mapper writes
// <output_path>/summary.json next to its models.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "base/reconstruction.h"
#include "colmap_ext/matching/pair_matching.h"
#include "colmap_ext/mapping/mapping_priors.h"
#include "colmap_ext/matching/block_pretester.h"
#include "parallel_sfm/parallel_mapper.h"
#include "retrieval/pair_retriever.h"

namespace colmap_ext {

struct MatchingStageFigures {
  std::string name;  // "matching", "expansion 1", "top-up", ...
  PairMatchingSummary pairs;  // with its pretest's figures, if it had one
  double seconds = 0;  // the stage's: pretest, matching and verification
};

// One image's ranked similarities, fitted power law and cut (paper Fig. 5).
struct SimilarityCurveFigures {
  std::string image;
  std::vector<double> scores;  // Eq. 4, best first
  double fit_a = 0, fit_b = 0;  // Eq. 3: y = a * x^b
  int cut = 0;   // the adaptive cut (or fixed count)
  int kept = 0;  // pairs kept, after the prior gate
};


struct MatcherSummary {
  int num_images = 0;                       // with descriptors
  std::vector<std::string> images_skipped;  // without descriptors
  size_t num_codebook_words = 0;
  bool codebook_read = false;  // from codebook_path, not trained
  int descriptor_dimension = 0;  // of the indexed global descriptors
  bool pca = false;              // they are a PCA of the VLADs
  std::string index;             // "exact" or "hnsw"
  size_t num_retrieved_pairs = 0;
  std::vector<int> pairs_per_image;  // neighbours kept by each image's query
  std::vector<SimilarityCurveFigures> similarity_curves;  // a few images
  std::optional<retrieval::PriorGateSummary> priors;  // none: not read (off)
  retrieval::RetrievalTimings retrieval_seconds;
  int num_ranks = 1;
  std::vector<MatchingStageFigures> stages;
  bool complete = false;  // false: interrupted, rerun to continue
  double seconds = 0;
};

std::string MatcherSummaryJson(const MatcherSummary& summary);

// Where an MPI run's cluster came from: the rank that mapped it, or that
// found it in the workspace from an earlier run (reused).
struct ClusterOrigin {
  int rank = -1;
  bool reused = false;
};

struct MapperSummary {
  size_t num_images = 0;  // in the view graph
  size_t num_edges = 0;
  int num_ranks = 1;
  // MPI runs, per cluster: rank 0 reads every cluster back from the
  // workspace, so the report's clusters_reused says nothing there.
  std::vector<ClusterOrigin> cluster_origins;
  const parallel_sfm::ParallelMapperReport* report = nullptr;
  const std::vector<colmap::Reconstruction>* models = nullptr;
  // The GPS priors read for georeferencing (null: not read).
  const MappingPriors* priors = nullptr;
  double seconds = 0;
};

std::string MapperSummaryJson(const MapperSummary& summary);

// Writes `json` to `path` atomically (complete or not at all) and says so.
void WriteSummaryFile(const std::string& path, const std::string& json);

}  // namespace colmap_ext
