// Options of `colmap vlad_hnsw_matcher` and their registration with COLMAP's
// OptionManager under the section "VladHnswMatching".
#pragma once

#include <string>

#include "colmap_ext/matching/block_matcher.h"
#include "colmap_ext/options/option_registry.h"
#include "retrieval/pair_pretest.h"
#include "retrieval/pair_retriever.h"
#include "retrieval/topup_pairs.h"
#include "retrieval/expansion_pairs.h"
#include "util/option_manager.h"

namespace colmap_ext {

struct VladHnswMatchingOptions {
  // The retrieval itself (paper defaults; see retrieval/pair_retriever.h);
  // its index.type and selection.mode come from the two texts below.
  retrieval::PairRetrieverOptions retrieval;
  // Global index: auto (exact search up to auto_max_exact_images, HNSW
  // above), hnsw (paper) or exact.
  std::string index_type = "auto";
  // Pairs kept per image: adaptive (paper, Eqs. 3-4) or fixed.
  std::string selection = "adaptive";
  // Position priors (GPS) vetoing far VLAD pairs and topping up images
  // whose cut is short (retrieval/position_priors.h): auto (when at least
  // half of the images have one), on, or off (the paper's method).
  std::string use_priors = "auto";
  // The priors are WGS84 latitude, longitude, height (feature_extractor's
  // EXIF GPS); 0: already metres in a local frame.
  bool prior_is_gps = true;
  // Codebook file: read when it exists (a later flight of the same survey
  // reuses it), otherwise trained and written there. Empty: train, no file.
  std::string codebook_path;
  // Also write the retrieved pairs here, one "name1 name2" per line (what
  // `colmap matches_importer --match_type pairs` reads). Empty: no file.
  std::string match_list_path;
  // Write the run's figures here as JSON (images, pairs per image, each
  // matching stage's pairs and times; colmap_ext/reporting/run_summary.h), also when
  // interrupted. Empty: no file.
  std::string summary_path;
  // Folder for the quality report: report.html and the summary.json it
  // shows (colmap_ext/reporting/quality_report.h); created if missing. Empty: none.
  std::string report_path;
  // Retrieve and write match_list_path only; leave the database untouched.
  bool retrieval_only = false;
  // Rounds of match-graph expansion every image takes after matching the
  // retrieved pairs: each matches pairs A-C that close verified A-B, B-C and
  // are chained by their inlier matches (retrieval/expansion_pairs.h), >= 0.
  // Not in the paper, which stops at retrieval (0). After them, up to
  // expansion.max_follow_up_rounds more for the images whose last round
  // still found them a partner among their expansion.num_strong_partners
  // strongest (none when 0). 2: a third round for every image costs a dense
  // survey more than it gives (docs/benchmarks.md).
  int expansion_rounds = 2;
  // Per round, candidates kept per image and the chained matches a
  // candidate needs; the follow-ups' strong partners and their number
  // (constants: 8, 30 (twice the inliers a pair needs), 10 and 8).
  retrieval::ExpansionOptions expansion;
  // Descriptor matching of the pairs: exact (ours: exact nearest neighbours,
  // ~8x faster than COLMAP's; docs/benchmarks.md) or colmap
  // (COLMAP 3.8's FLANN matcher). Verification is COLMAP's in both.
  std::string descriptor_matcher = "exact";
  // The geometric pretest (retrieval/pair_pretest.h; not in the paper): a
  // candidate's largest-scale features matched, a homography fitted; the
  // full matching only for pairs with enough inliers; each block's just
  // before its matching, where it is matched (on its MPI rank). Its options
  // are matching.pretest (below). Pretest the retrieved pairs too, so that
  // pairs bound to fail are not matched.
  bool pretest_retrieved = true;
  // Top-up after the expansion rounds (retrieval/topup_pairs.h): an image
  // with fewer than topup.min_partners verified partners (0: no top-up)
  // pretests its topup.num_neighbors most similar images by VLAD; the pairs
  // that pass are matched.
  retrieval::TopUpOptions topup;
  // The matcher's kind (from the text above), its feature cache and the
  // pretest's options.
  BlockMatcherOptions matching;
  // Pairs matched and committed to the database at a time, > 0: what an
  // interruption can lose at most, and how long Ctrl-C may take to stop.
  int block_size = 100;
  // Seconds to wait for a database lock that another process holds, >= 0.
  double lock_timeout = 60;

  [[nodiscard]] bool Check() const;
};

// Registers every field as --VladHnswMatching.<name> with its default; the
// registry keeps their values readable (the run summary's "options").
void AddVladHnswMatchingOptions(OptionRegistry* registry,
                                VladHnswMatchingOptions* options);
// The same, when nothing reads the values back.
void AddVladHnswMatchingOptions(colmap::OptionManager* manager,
                                VladHnswMatchingOptions* options);

// After parsing: the mode texts into the retrieval's enums; false (with an
// ERROR naming the allowed values) for a text that names none.
[[nodiscard]] bool ParseModes(VladHnswMatchingOptions* options);

}  // namespace colmap_ext
