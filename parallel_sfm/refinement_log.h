// parallel_mapper's log lines of the final refinement: each step as it is
// done, a bundle adjustment's progress at most every 30 s, and each model's
// outcome.
#pragma once

#include "common/stop.h"
#include "parallel_sfm/global_refinement.h"
#include "sfm/incremental_mapper.h"

namespace colmap_ext {
namespace parallel_sfm {

// The monitor RefineGlobally reports to: the lines above, stopped by `stop`.
RefinementMonitor RefinementLines(StopCallback stop);

// One refined model's figures, and a WARNING when its tie-point BA did not
// converge.
void PrintRefinement(const RefinementSummary& s,
                     const colmap::IncrementalMapper::Options& mapper,
                     int colmap_refinement_max_images);

}  // namespace parallel_sfm
}  // namespace colmap_ext
