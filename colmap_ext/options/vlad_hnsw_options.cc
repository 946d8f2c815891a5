#include "colmap_ext/options/vlad_hnsw_options.h"

#include "colmap_ext/commands/command_util.h"
#include "colmap_ext/options/mode_option.h"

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
  CHECK_OPTION_GE(expansion_rounds, 0);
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
  return matching.Check() && retrieval.Check() &&
         expansion.Check() && topup.Check();
}

namespace {

void AddCodebookOptions(OptionRegistry* m,
                        retrieval::PairRetrieverOptions* r) {
  m->AddDefaultOption("VladHnswMatching.num_words", &r->codebook.num_words,
                      "visual words k of the codebook (paper: 256)");
  m->AddDefaultOption("VladHnswMatching.codebook_image_fraction",
                      &r->codebook_image_fraction,
                      "fraction p of images that train the codebook, (0, 1]");
  m->AddDefaultOption("VladHnswMatching.codebook_features_per_image",
                      &r->codebook_features_per_image,
                      "largest-scale features h per training image");
  m->AddDefaultOption("VladHnswMatching.seed", &r->codebook.seed,
                      "seed of the training-image sample, PCA and k-means");
}

void AddIndexOptions(OptionRegistry* m, VladHnswMatchingOptions* o) {
  retrieval::PairRetrieverOptions* r = &o->retrieval;
  m->AddDefaultOption("VladHnswMatching.max_num_features",
                      &r->max_num_features,
                      "largest-scale features aggregated per VLAD");
  m->AddDefaultOption("VladHnswMatching.index_type", &o->index_type,
                      "auto, hnsw (paper) or exact");
  m->AddDefaultOption("VladHnswMatching.hnsw_m", &r->index.hnsw_m,
                      "HNSW friend number M (paper: 32)");
  m->AddDefaultOption("VladHnswMatching.hnsw_ef_search",
                      &r->index.hnsw_ef_search,
                      "HNSW candidate list while searching, >= num_neighbors");
  m->AddDefaultOption("VladHnswMatching.pca_dim", &r->pca.dim,
                      "PCA dimension: -1 auto, 0 raw VLAD (paper), > 0 reduce");
}

void AddSelectionOptions(OptionRegistry* m,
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
}

void AddPriorOptions(OptionRegistry* m, VladHnswMatchingOptions* o) {
  m->AddDefaultOption("VladHnswMatching.use_priors", &o->use_priors,
                      "GPS priors veto VLAD pairs that cannot overlap: auto, on or off (paper)");
  m->AddDefaultOption("VladHnswMatching.prior_is_gps", &o->prior_is_gps,
                      "priors are latitude, longitude, height; 0: metres");
}

}  // namespace

void AddVladHnswMatchingOptions(OptionRegistry* manager,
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
  manager->AddDefaultOption("VladHnswMatching.expansion_rounds",
                            &options->expansion_rounds,
                            "rounds matching pairs that close verified "
                            "triangles, then more for images still finding "
                            "strong partners; 0 off (paper)");
  manager->AddDefaultOption("VladHnswMatching.pretest_num_features",
                            &options->matching.pretest.num_features,
                            "largest-scale features per image the pretest "
                            "matches");
  manager->AddDefaultOption("VladHnswMatching.pretest_retrieved",
                            &options->pretest_retrieved,
                            "pretest the retrieved pairs before matching them");
  manager->AddDefaultOption("VladHnswMatching.topup_min_partners",
                            &options->topup.min_partners,
                            "images with fewer verified partners pretest more "
                            "VLAD neighbours; 0 off");
  manager->AddDefaultOption("VladHnswMatching.descriptor_matcher",
                            &options->descriptor_matcher,
                            "exact (BLAS, ours) or colmap (COLMAP's FLANN)");
  manager->AddDefaultOption("VladHnswMatching.block_size",
                            &options->block_size,
                            "pairs matched and committed at a time");
  manager->AddDefaultOption("VladHnswMatching.lock_timeout",
                            &options->lock_timeout,
                            "seconds to wait for another process's lock");
}

void AddVladHnswMatchingOptions(colmap::OptionManager* manager,
                                VladHnswMatchingOptions* options) {
  OptionRegistry registry(manager);
  AddVladHnswMatchingOptions(&registry, options);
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
         ParseMode<DescriptorMatcherType>(
             "VladHnswMatching.descriptor_matcher", options->descriptor_matcher,
             {{"exact", DescriptorMatcherType::kExact},
              {"colmap", DescriptorMatcherType::kColmap}},
             &options->matching.type);
}

}  // namespace colmap_ext
