// Which position priors georeference parallel_mapper's models
// (ParallelMapping.georeference): the database's priors of the view graph's
// images in a local east-north-up frame (prior_frame.h), less those that
// the matcher's rules find unusable (retrieval::PriorGate: missing, one
// position shared by more images than a rig has, far from every other).
// auto georeferences when at least half of the images keep a prior.
#pragma once

#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "colmap_ext/database/prior_frame.h"
#include "retrieval/position_priors.h"

namespace colmap_ext {

struct MappingPriors {
  // The usable priors by image name (m, in the frame about `origin`); empty
  // when the models are not georeferenced.
  std::unordered_map<std::string, Eigen::Vector3d> positions;
  std::optional<GeoOrigin> origin;
  // The images and their priors as the gate counted them.
  retrieval::PriorGateSummary counts;
  // What was decided, for the log: "georeferenced: ..." or "not ...: why".
  std::string decision;

  bool Used() const { return !positions.empty(); }
};

// `image_names` and `tvec_priors`: the view graph's images and their priors
// as stored (DatabaseViewGraph). Throws std::runtime_error for `mode` on
// when fewer than 3 images have a usable GPS prior.
MappingPriors ChooseMappingPriors(const std::vector<std::string>& image_names,
                                  const std::vector<Eigen::Vector3d>& tvec_priors,
                                  retrieval::PriorUse mode);

// origin.txt beside a georeferenced model: the frame and its WGS84 origin,
// as "key value" lines a user or script can read.
void WriteGeoreferenceFile(const std::string& path, const GeoOrigin& origin);

}  // namespace colmap_ext
