// What `colmap vlad_hnsw_matcher` says of its retrieval: progress lines
// during the long stages of a large survey, how the position priors were
// used, and the retrieval's figures.
#pragma once

#include "colmap_ext/reporting/run_summary.h"
#include "colmap_ext/options/vlad_hnsw_options.h"
#include "retrieval/pair_retriever.h"

namespace colmap_ext {

// A line at most every 30 s during each of the two long stages of a large
// survey's retrieval (a small survey's prints none):
// "Global descriptors [12000/50000 images]: 30s elapsed, about 1.6 min left",
// "Nearest-neighbour search [40960/100000 queries]: 30s elapsed, ...".
retrieval::RetrievalProgress RetrievalProgressLines();

// Says how the priors were used (nothing when they are off or absent), with
// a warning that counts the images paired by VLAD alone.
void ReportPriors(const VladHnswMatchingOptions& options,
                  const retrieval::PriorGateSummary* summary);

// The retrieval's figures, from the summary that also goes to summary.json;
// `word_dimension`: that of the codebook's words (SIFT's 128).
void PrintRetrievalSummary(const MatcherSummary& summary, int word_dimension);

}  // namespace colmap_ext
