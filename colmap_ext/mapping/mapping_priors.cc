#include "colmap_ext/mapping/mapping_priors.h"

#include <fstream>
#include <iomanip>
#include <stdexcept>

namespace colmap_ext {

MappingPriors ChooseMappingPriors(const std::vector<std::string>& image_names,
                                  const std::vector<Eigen::Vector3d>& tvec_priors,
                                  const retrieval::PriorUse mode) {
  MappingPriors result;
  if (mode == retrieval::PriorUse::kOff) {
    result.decision = "not georeferenced (--ParallelMapping.georeference off)";
    return result;
  }
  const LocalPriors local = PriorsInLocalFrame(tvec_priors, /*is_gps=*/true);
  const retrieval::PriorGate gate(retrieval::PriorOptions(), local.positions);
  result.counts = gate.Summary();
  const int usable = result.counts.num_usable;
  const int total = static_cast<int>(image_names.size());
  const std::string counted =
      std::to_string(usable) + " of " + std::to_string(total) +
      " images have a usable GPS prior (" +
      std::to_string(result.counts.num_missing) + " none, " +
      std::to_string(result.counts.num_shared) + " at a shared placeholder, " +
      std::to_string(result.counts.num_outliers) + " far from all others)";
  if (usable < 3 || (mode == retrieval::PriorUse::kAuto && 2 * usable < total)) {
    if (mode == retrieval::PriorUse::kOn) {
      throw std::runtime_error(
          "--ParallelMapping.georeference on, but only " + counted +
          "; georeferencing needs at least 3. Extract features from images "
          "with GPS EXIF tags (colmap feature_extractor stores them as the "
          "images' priors), or pass --ParallelMapping.georeference off");
    }
    result.decision = "not georeferenced: " + counted +
                      (usable >= 3 ? "; auto needs half of them" : "");
    return result;
  }
  for (size_t i = 0; i < image_names.size(); ++i) {
    if (gate.Usable(static_cast<int>(i))) {
      result.positions.emplace(image_names[i], *local.positions[i]);
    }
  }
  result.origin = local.origin;
  result.decision = "georeferenced: " + counted;
  return result;
}

void WriteGeoreferenceFile(const std::string& path, const GeoOrigin& origin) {
  std::ofstream file(path);
  file << "# parallel_mapper: this model is georeferenced by the images' GPS\n"
          "# priors. Its frame: east-north-up (x east, y north, z up), metres,\n"
          "# about the origin below (WGS84 latitude, longitude in degrees;\n"
          "# height in metres as the images' GPS altitude gives it).\n"
       << std::setprecision(12) << "frame ENU\n"
       << "units metres\n"
       << "origin_latitude " << origin.latitude << "\n"
       << "origin_longitude " << origin.longitude << "\n"
       << "origin_height " << origin.height << "\n";
  file.close();
  if (!file) throw std::runtime_error("cannot write " + path);
}

}  // namespace colmap_ext
