// Options of `colmap vlad_hnsw_matcher` and their registration with COLMAP's
// OptionManager under the section "VladHnswMatching".
#pragma once

#include <string>

#include "retrieval/pair_retriever.h"
#include "util/option_manager.h"

namespace colmap_ext {

struct VladHnswMatchingOptions {
  // The retrieval itself (paper defaults; see retrieval/pair_retriever.h).
  retrieval::PairRetrieverOptions retrieval;
  // Codebook file: read when it exists (a later flight of the same survey
  // reuses it), otherwise trained and written there. Empty: train, no file.
  std::string codebook_path;
  // Also write the retrieved pairs here, one "name1 name2" per line (what
  // `colmap matches_importer --match_type pairs` reads). Empty: no file.
  std::string match_list_path;
  // Retrieve and write match_list_path only; leave the database untouched.
  bool retrieval_only = false;

  [[nodiscard]] bool Check() const;
};

// Registers every field as --VladHnswMatching.<name> with its default.
void AddVladHnswMatchingOptions(colmap::OptionManager* manager,
                                VladHnswMatchingOptions* options);

}  // namespace colmap_ext
