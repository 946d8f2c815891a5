#include "colmap_ext/vlad_hnsw_options.h"

#include "colmap_ext/command_util.h"
#include "colmap_ext/mode_option.h"

namespace colmap_ext {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;

bool VladHnswMatchingOptions::Check() const {
  if (!OptionRule(!retrieval_only || !match_list_path.empty(),
                  "--VladHnswMatching.retrieval_only 1 writes the retrieved "
                  "pairs only to a match list: pass "
                  "--VladHnswMatching.match_list_path FILE")) {
    return false;
  }
  CHECK_OPTION_GE(transitive_iterations, 0);
  // The report shows the matching; a retrieval-only run has none.
  if (!OptionRule(!retrieval_only || report_path.empty(),
                  "--VladHnswMatching.report_path shows the matching, which "
                  "--VladHnswMatching.retrieval_only 1 does not run: leave "
                  "report_path empty (summary_path still writes the "
                  "retrieval's figures)")) {
    return false;
  }
  CHECK_OPTION_GT(block_size, 0);
  CHECK_OPTION_GE(lock_timeout, 0);
  return matching.Check() && retrieval.Check() && footprint.Check() &&
         transitive.Check() && topup.Check();
}

namespace {

void AddCodebookOptions(colmap::OptionManager* m,
                        retrieval::PairRetrieverOptions* r) {
  m->AddDefaultOption("VladHnswMatching.num_words", &r->codebook.num_words,
                      "visual words k of the codebook (paper: 256)");
  m->AddDefaultOption("VladHnswMatching.codebook_image_fraction",
                      &r->codebook_image_fraction,
                      "fraction p of images that train the codebook, (0, 1]");
  m->AddDefaultOption("VladHnswMatching.codebook_features_per_image",
                      &r->codebook_features_per_image,
                      "largest-scale features h per training image");
  m->AddDefaultOption("VladHnswMatching.codebook_num_iterations",
                      &r->codebook.num_iterations, "Lloyd k-means iterations");
  m->AddDefaultOption("VladHnswMatching.codebook_max_points_per_word",
                      &r->codebook.max_points_per_word,
                      "k-means subsamples to this many descriptors per word");
  m->AddDefaultOption("VladHnswMatching.seed", &r->codebook.seed,
                      "seed of the training-image sample, PCA and k-means");
}

void AddIndexOptions(colmap::OptionManager* m, VladHnswMatchingOptions* o) {
  retrieval::PairRetrieverOptions* r = &o->retrieval;
  m->AddDefaultOption("VladHnswMatching.max_num_features",
                      &r->max_num_features,
                      "largest-scale features aggregated per VLAD");
  m->AddDefaultOption("VladHnswMatching.index_type", &o->index_type,
                      "auto, hnsw (paper) or exact");
  m->AddDefaultOption("VladHnswMatching.auto_max_raw_images",
                      &r->auto_max_raw_images,
                      "pca_dim -1: raw VLAD up to this many images, PCA above");
  m->AddDefaultOption("VladHnswMatching.auto_max_exact_images",
                      &r->auto_max_exact_images,
                      "index_type auto: exact search up to this many images");
  m->AddDefaultOption("VladHnswMatching.hnsw_m", &r->index.hnsw_m,
                      "HNSW friend number M (paper: 32)");
  m->AddDefaultOption("VladHnswMatching.hnsw_ef_construction",
                      &r->index.hnsw_ef_construction,
                      "HNSW candidate list while building");
  m->AddDefaultOption("VladHnswMatching.hnsw_ef_search",
                      &r->index.hnsw_ef_search,
                      "HNSW candidate list while searching, >= num_neighbors");
  m->AddDefaultOption("VladHnswMatching.pca_dim", &r->pca.dim,
                      "PCA dimension: -1 auto, 0 raw VLAD (paper), > 0 reduce");
  m->AddDefaultOption("VladHnswMatching.pca_eigen_power", &r->pca.eigen_power,
                      "PCA eigenvalue power: 0 projects, -0.5 whitens");
  m->AddDefaultOption("VladHnswMatching.pca_max_training_vectors",
                      &r->pca.max_training_vectors,
                      "VLADs sampled to learn the PCA");
}

void AddSelectionOptions(colmap::OptionManager* m,
                         VladHnswMatchingOptions* o) {
  retrieval::PairRetrieverOptions* r = &o->retrieval;
  m->AddDefaultOption("VladHnswMatching.selection", &o->selection,
                      "adaptive (paper) or fixed");
  m->AddDefaultOption("VladHnswMatching.num_neighbors",
                      &r->selection.num_neighbors,
                      "neighbours retrieved per image for the fit (paper: 300)");
  m->AddDefaultOption("VladHnswMatching.std_multiplier",
                      &r->selection.std_multiplier,
                      "k of the separation line mean + k * std");
  m->AddDefaultOption("VladHnswMatching.min_num_pairs",
                      &r->selection.min_num_pairs,
                      "adaptive: keep at least this many pairs per image");
  m->AddDefaultOption("VladHnswMatching.fixed_num_neighbors",
                      &r->selection.fixed_num_neighbors,
                      "fixed: pairs kept per image");
  m->AddDefaultOption("VladHnswMatching.query_expansion",
                      &r->query_expansion,
                      "re-query with the mean of this many neighbours; 0 off");
  m->AddDefaultOption("VladHnswMatching.num_threads", &r->num_threads,
                      "VLAD threads; -1 uses all cores");
}

void AddPriorOptions(colmap::OptionManager* m, VladHnswMatchingOptions* o) {
  retrieval::PriorOptions* p = &o->retrieval.priors;
  m->AddDefaultOption("VladHnswMatching.use_priors", &o->use_priors,
                      "GPS priors gate the VLAD pairs: auto, on or off (paper)");
  m->AddDefaultOption("VladHnswMatching.prior_is_gps", &o->prior_is_gps,
                      "priors are latitude, longitude, height; 0: metres");
  m->AddDefaultOption("VladHnswMatching.prior_gate", &o->prior_gate,
                      "gate shape: learned (from verified pairs) or fixed");
  m->AddDefaultOption("VladHnswMatching.prior_gate_spacings", &p->gate_spacings,
                      "fixed gate radius in local spacings of the priors");
  m->AddDefaultOption("VladHnswMatching.prior_across_scale", &p->across_scale,
                      "fixed gate: distances across the track count this much less");
  retrieval::FootprintOptions* f = &o->footprint;
  m->AddDefaultOption("VladHnswMatching.prior_core_spacings", &f->core_spacings,
                      "learned: first-round gate radius in local spacings");
  m->AddDefaultOption("VladHnswMatching.prior_reach_margin", &f->reach_margin,
                      "learned: gate reaches this times the fitted footprint");
  m->AddDefaultOption("VladHnswMatching.prior_footprint_min_images",
                      &f->min_images,
                      "learned: fewest images with verified first-round pairs");
  m->AddDefaultOption("VladHnswMatching.prior_footprint_min_samples",
                      &f->min_samples,
                      "learned: fewest verified first-round pair ends");
  m->AddDefaultOption("VladHnswMatching.prior_min_pairs", &p->min_pairs,
                      "adaptive: pairs kept per gated image at least");
  m->AddDefaultOption("VladHnswMatching.prior_min_pairs_share",
                      &p->min_pairs_share,
                      "... but at most this share of those within the gate");
  m->AddDefaultOption("VladHnswMatching.prior_line_min_pairs_share",
                      &p->line_min_pairs_share,
                      "... or this share where the priors lie on one line");
  m->AddDefaultOption("VladHnswMatching.prior_spacing_neighbors",
                      &p->spacing_neighbors,
                      "nearest priors whose spacing sets the local scale");
  m->AddDefaultOption("VladHnswMatching.prior_outlier_spacings",
                      &p->outlier_spacings,
                      "a prior this many spacings from all others is ignored");
  m->AddDefaultOption("VladHnswMatching.prior_max_images_per_position",
                      &p->max_images_per_position,
                      "more images at one position: a placeholder, ignored");
}

}  // namespace

void AddVladHnswMatchingOptions(colmap::OptionManager* manager,
                                VladHnswMatchingOptions* options) {
  AddCodebookOptions(manager, &options->retrieval);
  AddIndexOptions(manager, options);
  AddSelectionOptions(manager, options);
  AddPriorOptions(manager, options);
  manager->AddDefaultOption("VladHnswMatching.codebook_path",
                            &options->codebook_path,
                            "codebook file: read if it exists, else written");
  manager->AddDefaultOption("VladHnswMatching.match_list_path",
                            &options->match_list_path,
                            "also write the pairs here (matches_importer format)");
  manager->AddDefaultOption("VladHnswMatching.summary_path",
                            &options->summary_path,
                            "write the run's figures here as JSON");
  manager->AddDefaultOption("VladHnswMatching.report_path",
                            &options->report_path,
                            "write report.html and summary.json into this folder");
  manager->AddDefaultOption("VladHnswMatching.retrieval_only",
                            &options->retrieval_only,
                            "only write match_list_path; do not match");
  manager->AddDefaultOption("VladHnswMatching.transitive_iterations",
                            &options->transitive_iterations,
                            "rounds matching pairs that close verified "
                            "triangles; 0 off (paper); not with retrieval_only");
  manager->AddDefaultOption("VladHnswMatching.transitive_max_pairs_per_image",
                            &options->transitive.max_pairs_per_image,
                            "expansion pairs kept per image and round");
  manager->AddDefaultOption("VladHnswMatching.transitive_min_chained_matches",
                            &options->transitive.min_chained_matches,
                            "expansion pairs need this many keypoints of a "
                            "common neighbour inliers with both; 0 triangles "
                            "alone");
  manager->AddDefaultOption("VladHnswMatching.pretest_num_features",
                            &options->matching.pretest.num_features,
                            "largest-scale features per image the pretest "
                            "matches");
  manager->AddDefaultOption("VladHnswMatching.pretest_min_inliers",
                            &options->matching.pretest.min_num_inliers,
                            "homography inliers a pair needs to pass the "
                            "pretest, >= 4");
  manager->AddDefaultOption("VladHnswMatching.pretest_retrieved",
                            &options->pretest_retrieved,
                            "pretest the retrieved pairs before matching them");
  manager->AddDefaultOption("VladHnswMatching.topup_min_partners",
                            &options->topup.min_partners,
                            "images with fewer verified partners pretest more "
                            "VLAD neighbours; 0 off");
  manager->AddDefaultOption("VladHnswMatching.topup_partner_ratio",
                            &options->topup.partner_ratio,
                            "...and fewer than this share of their partners' "
                            "median count, 0..1; 0 off");
  manager->AddDefaultOption("VladHnswMatching.topup_num_neighbors",
                            &options->topup.num_neighbors,
                            "VLAD neighbours a weak image pretests");
  manager->AddDefaultOption("VladHnswMatching.descriptor_matcher",
                            &options->descriptor_matcher,
                            "exact (BLAS, ours) or colmap (COLMAP's FLANN)");
  manager->AddDefaultOption("VladHnswMatching.feature_cache_size",
                            &options->matching.feature_cache_size,
                            "images whose features matching keeps in memory");
  manager->AddDefaultOption("VladHnswMatching.block_size",
                            &options->block_size,
                            "pairs matched and committed at a time");
  manager->AddDefaultOption("VladHnswMatching.lock_timeout",
                            &options->lock_timeout,
                            "seconds to wait for another process's lock");
}

bool ParseModes(VladHnswMatchingOptions* options) {
  using retrieval::IndexType;
  using retrieval::PriorUse;
  using retrieval::SelectionMode;
  return ParseMode<IndexType>("VladHnswMatching.index_type", options->index_type,
                              {{"auto", IndexType::kAuto},
                               {"hnsw", IndexType::kHnsw},
                               {"exact", IndexType::kExact}},
                              &options->retrieval.index.type) &&
         ParseMode<SelectionMode>("VladHnswMatching.selection",
                                  options->selection,
                                  {{"adaptive", SelectionMode::kAdaptive},
                                   {"fixed", SelectionMode::kFixed}},
                                  &options->retrieval.selection.mode) &&
         ParseMode<PriorUse>("VladHnswMatching.use_priors", options->use_priors,
                             {{"auto", PriorUse::kAuto},
                              {"on", PriorUse::kOn},
                              {"off", PriorUse::kOff}},
                             &options->retrieval.priors.use) &&
         ParseMode<bool>("VladHnswMatching.prior_gate", options->prior_gate,
                         {{"learned", true}, {"fixed", false}},
                         &options->footprint.learn) &&
         ParseMode<DescriptorMatcherType>(
             "VladHnswMatching.descriptor_matcher", options->descriptor_matcher,
             {{"exact", DescriptorMatcherType::kExact},
              {"colmap", DescriptorMatcherType::kColmap}},
             &options->matching.type);
}

}  // namespace colmap_ext
