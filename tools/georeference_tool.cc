// Position priors of a generated survey, and how far a model's camera centres
// lie from the truth with no alignment at all (tests and
// scripts/bench_georeference.sh).
//
//   georeference_tool write_priors --database_path DB --truth TRUTH_DIR
//       [--noise 5] [--height_noise 5] [--outlier_share 0]
//       [--outlier_distance 100] [--height_drift 0] [--seed 1]
//     Replaces every image's prior (images.prior_tx, ty, tz: WGS84 latitude,
//     longitude, height, as feature_extractor stores EXIF GPS) with its true
//     camera centre (TRUTH_DIR/images.txt, the survey simulator's world frame)
//     plus a normal error per axis; `outlier_share` of the images (every
//     round(1 / share)-th by name) moved `outlier_distance` m east; the
//     heights off by a slow drift rising from 0 to `height_drift` m along the
//     images in name order and back (a GPS height that wanders, as real ones do).
//   georeference_tool check --model MODEL_DIR --truth TRUTH_DIR [--frame enu]
//     MODEL_DIR holds a COLMAP model and its georeference.txt (parallel_mapper's
//     east-north-up frame about a WGS84 origin), or with --frame ecef a model
//     in WGS84 earth-centred coordinates (colmap model_aligner
//     --alignment_type ecef). Prints one line,
//     "images rms rms_horizontal rms_height largest": the camera centres'
//     distances (m) to the truth, each centre taken to the truth's frame
//     through WGS84, with no similarity fitted.
//
// The truth's frame is the survey simulator's: east-north-up about its
// GeoOrigin (tools/survey_simulator/survey_output.h).
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <sstream>
#include <string>

#include <boost/program_options.hpp>

#include "base/database.h"
#include "base/gps.h"
#include "base/reconstruction.h"
#include "tools/survey_simulator/survey_output.h"

namespace {

namespace po = boost::program_options;
namespace sim = colmap_ext::simulator;

std::map<std::string, Eigen::Vector3d> TrueCentres(const std::string& truth) {
  colmap::Reconstruction model;
  model.ReadText(truth);
  std::map<std::string, Eigen::Vector3d> centres;
  for (const auto& [id, image] : model.Images()) {
    centres[image.Name()] = image.ProjectionCenter();
  }
  return centres;
}

int WritePriors(const po::variables_map& vm) {
  const auto centres = TrueCentres(vm["truth"].as<std::string>());
  const double noise = vm["noise"].as<double>();
  const double height_noise = vm["height_noise"].as<double>();
  const double outlier_share = vm["outlier_share"].as<double>();
  const double drift = vm["height_drift"].as<double>();
  const int every =
      outlier_share > 0 ? static_cast<int>(std::lround(1 / outlier_share)) : 0;
  std::mt19937 rng(vm["seed"].as<int>());
  std::normal_distribution<double> normal(0, 1);
  colmap::Database database(vm["database_path"].as<std::string>());
  std::map<std::string, colmap::Image> images;
  for (const colmap::Image& image : database.ReadAllImages()) {
    images[image.Name()] = image;
  }
  const sim::GeoOrigin origin;
  int index = 0, num_outliers = 0;
  const int n = static_cast<int>(images.size());
  colmap::DatabaseTransaction transaction(&database);
  for (auto& [name, image] : images) {
    const auto truth = centres.find(name);
    if (truth == centres.end()) {
      std::cerr << "ERROR: " << name << " is not in the truth model" << std::endl;
      return EXIT_FAILURE;
    }
    Eigen::Vector3d position =
        truth->second + Eigen::Vector3d(noise * normal(rng), noise * normal(rng),
                                        height_noise * normal(rng));
    // 0 -> drift -> 0 over the images, in name order (strip by strip).
    const double t = n > 1 ? static_cast<double>(index) / (n - 1) : 0;
    position.z() += drift * std::sin(M_PI * t);
    if (every > 0 && index % every == every / 2) {
      position.x() += vm["outlier_distance"].as<double>();
      ++num_outliers;
    }
    image.TvecPrior() = sim::WorldToGps(position, origin);
    database.UpdateImage(image);
    ++index;
  }
  std::cout << "priors written for " << index << " images (" << num_outliers
            << " outliers)" << std::endl;
  return EXIT_SUCCESS;
}

// The WGS84 origin of parallel_mapper's georeference.txt.
bool ReadOrigin(const std::string& path, Eigen::Vector3d* origin) {
  std::ifstream file(path);
  std::string line;
  int found = 0;
  while (std::getline(file, line)) {
    std::istringstream fields(line);
    std::string key;
    double value;
    if (!(fields >> key >> value)) continue;
    if (key == "origin_latitude") (*origin)(0) = value, ++found;
    if (key == "origin_longitude") (*origin)(1) = value, ++found;
    if (key == "origin_height") (*origin)(2) = value, ++found;
  }
  return found == 3;
}

int Check(const po::variables_map& vm) {
  const std::string model_path = vm["model"].as<std::string>();
  const bool ecef = vm["frame"].as<std::string>() == "ecef";
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  if (!ecef && !ReadOrigin(model_path + "/georeference.txt", &origin)) {
    std::cerr << "ERROR: " << model_path
              << "/georeference.txt has no origin: the model is not "
                 "georeferenced" << std::endl;
    return EXIT_FAILURE;
  }
  colmap::Reconstruction model;
  model.Read(model_path);
  const auto truth = TrueCentres(vm["truth"].as<std::string>());
  const colmap::GPSTransform gps(colmap::GPSTransform::WGS84);
  const sim::GeoOrigin truth_origin;
  std::vector<Eigen::Vector3d> enu;
  std::vector<std::string> names;
  for (const colmap::image_t id : model.RegImageIds()) {
    names.push_back(model.Image(id).Name());
    enu.push_back(model.Image(id).ProjectionCenter());
  }
  const std::vector<Eigen::Vector3d> ell =
      ecef ? gps.XYZToEll(enu) : gps.ENUToEll(enu, origin(0), origin(1), origin(2));
  // EllToENU's frame is about its first point: the truth's origin goes first.
  std::vector<Eigen::Vector3d> with_origin = {Eigen::Vector3d(
      truth_origin.latitude, truth_origin.longitude, truth_origin.altitude)};
  with_origin.insert(with_origin.end(), ell.begin(), ell.end());
  const std::vector<Eigen::Vector3d> in_truth =
      gps.EllToENU(with_origin, truth_origin.latitude, truth_origin.longitude);
  double sum = 0, sum_horizontal = 0, sum_height = 0, largest = 0;
  int count = 0;
  for (size_t i = 0; i < names.size(); ++i) {
    const auto t = truth.find(names[i]);
    if (t == truth.end()) continue;
    const Eigen::Vector3d d = in_truth[i + 1] - t->second;
    sum += d.squaredNorm();
    sum_horizontal += d.head<2>().squaredNorm();
    sum_height += d.z() * d.z();
    largest = std::max(largest, d.norm());
    ++count;
  }
  if (count == 0) {
    std::cerr << "ERROR: no image of the model is in the truth" << std::endl;
    return EXIT_FAILURE;
  }
  std::cout << count << " " << std::sqrt(sum / count) << " "
            << std::sqrt(sum_horizontal / count) << " "
            << std::sqrt(sum_height / count) << " " << largest << std::endl;
  return EXIT_SUCCESS;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  po::options_description d("georeference_tool write_priors | check");
  auto add = d.add_options();
  add("database_path", po::value<std::string>(), "write_priors: the database");
  add("truth", po::value<std::string>(), "the truth model's folder (text)");
  add("model", po::value<std::string>(), "check: the model's folder");
  add("frame", po::value<std::string>()->default_value("enu"),
      "check: enu (georeference.txt) or ecef");
  add("noise", po::value<double>()->default_value(5), "east / north error (m)");
  add("height_noise", po::value<double>()->default_value(5), "height error (m)");
  add("outlier_share", po::value<double>()->default_value(0), "share of outliers");
  add("outlier_distance", po::value<double>()->default_value(100), "outliers' offset east (m)");
  add("height_drift", po::value<double>()->default_value(0), "largest height drift (m)");
  add("seed", po::value<int>()->default_value(1), "seed of the errors");
  po::variables_map vm;
  try {
    po::store(po::parse_command_line(argc - 1, argv + 1, d), vm);
    po::notify(vm);
  } catch (const std::exception& e) {
    std::cerr << "ERROR: " << e.what() << "\n" << d << std::endl;
    return EXIT_FAILURE;
  }
  if (mode == "write_priors" && vm.count("database_path") && vm.count("truth")) {
    return WritePriors(vm);
  }
  if (mode == "check" && vm.count("model") && vm.count("truth")) return Check(vm);
  std::cerr << "usage: georeference_tool write_priors --database_path DB "
               "--truth DIR [...] | check --model DIR --truth DIR\n"
            << d << std::endl;
  return EXIT_FAILURE;
}
