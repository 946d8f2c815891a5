// survey_simulator: renders a simulated UAV survey with ground truth.
//
//   survey_simulator --output DIR [--strips 4] [--stations_per_strip 10]
//                    [--rig nadir|oblique] [--seed 1] ...   (-h lists all)
//
// Writes DIR/images/*.jpg (EXIF GPS, focal length), DIR/truth/ (the true
// poses as a COLMAP text model: cameras.txt, images.txt, empty
// points3D.txt), DIR/truth_pairs.txt (views whose footprints overlap, in the
// match-list format of `colmap matches_importer`) and DIR/survey.txt (the
// options used).
#include <omp.h>

#include <filesystem>
#include <fstream>
#include <iostream>

#include <boost/program_options.hpp>

#include "tools/survey_simulator/footprint.h"
#include "tools/survey_simulator/survey_output.h"
#include "util/timer.h"

namespace po = boost::program_options;
namespace sim = colmap_ext::simulator;

namespace {

struct Options {
  std::string output;
  sim::FlightPlanOptions plan;
  sim::CameraOptions camera;
  sim::SceneOptions scene;
  sim::OverlapOptions overlap;
  sim::GeoOrigin geo;
  int seed = 1;
  double gps_noise = 0;  // m, std. dev. of the EXIF position per axis
  int jpeg_quality = 92;
  bool write_images = true;
  int num_threads = -1;
};

bool Parse(int argc, char** argv, Options* o) {
  po::options_description d("survey_simulator options");
  auto add = d.add_options();
  add("help,h", "print the options");
  add("output", po::value(&o->output)->required(), "output folder (created; must be empty)");
  add("seed", po::value(&o->seed)->default_value(o->seed), "seed of the scene and the flight noise");
  add("strips", po::value(&o->plan.num_strips)->default_value(o->plan.num_strips), "flight lines");
  add("stations_per_strip", po::value(&o->plan.stations_per_strip)->default_value(o->plan.stations_per_strip), "camera stations per flight line");
  add("rig", po::value(&o->plan.rig)->default_value(o->plan.rig), "nadir or oblique (nadir + 4 tilted cameras)");
  add("pattern", po::value(&o->plan.pattern)->default_value(o->plan.pattern), "grid (strips) or orbit (each strip a circle around the first station, cameras aimed at its ground point)");
  add("orbit_radius", po::value(&o->plan.orbit_radius)->default_value(o->plan.orbit_radius), "orbit: circle radius (m)");
  add("second_altitude", po::value(&o->plan.second_altitude)->default_value(o->plan.second_altitude), "> 0: a second grid flight over the site at this height (m)");
  add("oblique_tilt", po::value(&o->plan.oblique_tilt_deg)->default_value(o->plan.oblique_tilt_deg), "tilt of the oblique cameras (degrees)");
  add("altitude", po::value(&o->plan.altitude)->default_value(o->plan.altitude), "flying height above z = 0 (m)");
  add("forward_overlap", po::value(&o->plan.forward_overlap)->default_value(o->plan.forward_overlap), "nadir overlap along a strip");
  add("side_overlap", po::value(&o->plan.side_overlap)->default_value(o->plan.side_overlap), "nadir overlap between strips");
  add("heading", po::value(&o->plan.heading_deg)->default_value(o->plan.heading_deg), "direction of the first strip (degrees from east)");
  add("origin_x", po::value(&o->plan.origin_x)->default_value(o->plan.origin_x), "x of the first station (m)");
  add("origin_y", po::value(&o->plan.origin_y)->default_value(o->plan.origin_y), "y of the first station (m)");
  add("position_noise", po::value(&o->plan.position_noise)->default_value(o->plan.position_noise), "station position noise (m, std. dev.)");
  add("gps_noise", po::value(&o->gps_noise)->default_value(o->gps_noise), "GPS error of the EXIF position (m, std. dev. per axis; per station)");
  add("attitude_noise", po::value(&o->plan.attitude_noise_deg)->default_value(o->plan.attitude_noise_deg), "attitude noise (degrees, std. dev.)");
  add("prefix", po::value(&o->plan.prefix)->default_value(o->plan.prefix), "image name prefix");
  add("width", po::value(&o->camera.width)->default_value(o->camera.width), "image width (pixels)");
  add("height", po::value(&o->camera.height)->default_value(o->camera.height), "image height (pixels)");
  add("focal_length_35mm", po::value(&o->camera.focal_length_35mm)->default_value(o->camera.focal_length_35mm), "35 mm-equivalent focal length (mm)");
  add("k1", po::value(&o->camera.k1)->default_value(o->camera.k1), "radial distortion (SIMPLE_RADIAL k)");
  add("relief", po::value(&o->scene.relief)->default_value(o->scene.relief), "terrain relief amplitude (m)");
  add("building_density", po::value(&o->scene.building_density)->default_value(o->scene.building_density), "buildings per hectare");
  add("max_building_height", po::value(&o->scene.max_building_height)->default_value(o->scene.max_building_height), "tallest building (m)");
  add("road_spacing", po::value(&o->scene.road_spacing)->default_value(o->scene.road_spacing), "mean distance between roads (m)");
  add("repeat_period", po::value(&o->scene.repeat_period)->default_value(o->scene.repeat_period), "> 0: ground texture repeats with this period (m)");
  add("min_overlap", po::value(&o->overlap.min_overlap)->default_value(o->overlap.min_overlap), "truth pair: shared fraction of the smaller footprint");
  add("max_view_angle", po::value(&o->overlap.max_view_angle_deg)->default_value(o->overlap.max_view_angle_deg), "truth pair: largest angle between viewing directions (degrees)");
  add("latitude", po::value(&o->geo.latitude)->default_value(o->geo.latitude), "WGS84 latitude of the world origin");
  add("longitude", po::value(&o->geo.longitude)->default_value(o->geo.longitude), "WGS84 longitude of the world origin");
  add("jpeg_quality", po::value(&o->jpeg_quality)->default_value(o->jpeg_quality), "JPEG quality, 1-100");
  add("write_images", po::value(&o->write_images)->default_value(o->write_images), "0 renders without writing (benchmark)");
  add("num_threads", po::value(&o->num_threads)->default_value(o->num_threads), "render threads, <= 0 all cores");
  po::variables_map vm;
  po::store(po::parse_command_line(argc, argv, d), vm);
  if (vm.count("help")) {
    std::cout << d << std::endl;
    return false;
  }
  po::notify(vm);
  o->plan.seed = o->seed;
  o->scene.seed = o->seed;
  if (!o->plan.Check() || !o->camera.Check() || !o->scene.Check() ||
      !o->overlap.Check() || o->gps_noise < 0 || o->jpeg_quality < 1 || o->jpeg_quality > 100) {
    throw std::invalid_argument("an option is out of range (see the message above)");
  }
  return true;
}

// The scene must cover every footprint, obliques' far edges included.
Eigen::AlignedBox2d SceneExtent(const std::vector<sim::View>& views,
                                const sim::CameraRays& rays, double max_distance) {
  Eigen::AlignedBox2d box;
  for (const sim::View& view : views) {
    for (const auto& p : sim::ViewFootprint(view, rays, nullptr, max_distance)) box.extend(p);
  }
  const Eigen::Vector2d margin(50, 50);
  return Eigen::AlignedBox2d(box.min() - margin, box.max() + margin);
}

void RenderAll(const Options& o, const sim::Scene& scene, const sim::CameraRays& rays,
               const std::vector<sim::View>& views, const std::string& image_dir) {
  const std::vector<Eigen::Vector3d> gps_errors = sim::GpsErrors(views, o.gps_noise, o.seed);
  colmap::Timer timer;
  timer.Start();
  const int threads = o.num_threads > 0 ? o.num_threads : omp_get_max_threads();
  double render_seconds = 0, write_seconds = 0;
#pragma omp parallel for schedule(dynamic) num_threads(threads) reduction(+ : render_seconds, write_seconds)
  for (size_t i = 0; i < views.size(); ++i) {
    colmap::Timer t;
    t.Start();
    const sim::RgbImage image = sim::RenderView(scene, rays, views[i]);
    render_seconds += t.ElapsedSeconds();
    if (o.write_images) {
      t.Restart();
      const std::string path = image_dir + "/" + views[i].name;
      sim::WriteJpeg(image, path, o.jpeg_quality);
      sim::WriteExif(path, views[i].center + gps_errors[i], o.camera, o.geo);
      write_seconds += t.ElapsedSeconds();
    }
  }
  const double total = timer.ElapsedSeconds();
  std::cout << "Rendered " << views.size() << " images of " << o.camera.width << "x"
            << o.camera.height << " in " << total << " s on " << threads
            << " threads: " << views.size() / total << " images/s (ray casting + shading "
            << render_seconds / views.size() * 1000 << " ms per image per thread, JPEG + EXIF "
            << write_seconds / views.size() * 1000 << " ms)" << std::endl;
}

void WriteSummary(const std::string& path, int argc, char** argv) {
  std::ofstream file(path);
  for (int i = 0; i < argc; ++i) file << (i ? " " : "") << argv[i];
  file << '\n';
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  try {
    if (!Parse(argc, argv, &o)) return EXIT_SUCCESS;
    namespace fs = std::filesystem;
    if (fs::exists(o.output) && !fs::is_empty(o.output)) {
      throw std::invalid_argument(o.output + " is not empty; give a new folder");
    }
    const std::string image_dir = o.output + "/images", truth_dir = o.output + "/truth";
    fs::create_directories(image_dir);
    fs::create_directories(truth_dir);

    const std::vector<sim::View> views = sim::MakeFlightPlan(o.plan, o.camera);
    const sim::CameraRays rays(o.camera.ToColmap(1));
    const double max_distance = 5 * o.plan.altitude;
    const Eigen::AlignedBox2d extent = SceneExtent(views, rays, max_distance);
    colmap::Timer timer;
    timer.Start();
    const sim::Scene scene(o.scene, extent.min(), extent.max());
    const Eigen::Vector2d size = extent.sizes();
    const Eigen::Vector2d nadir = sim::NadirFootprintSize(o.plan, o.camera);
    std::cout << "Survey: " << views.size() << " images (" << o.plan.num_strips << " strips x "
              << o.plan.stations_per_strip << " stations x " << o.plan.NumCameras()
              << " cameras), nadir footprint " << nadir.x() << " x " << nadir.y()
              << " m, GSD " << 100 * nadir.x() / o.camera.width << " cm" << std::endl;
    std::cout << "Scene: " << size.x() << " x " << size.y() << " m, "
              << scene.Buildings().size() << " buildings, " << scene.Texture().Roads().size()
              << " roads, built in " << timer.ElapsedSeconds() << " s" << std::endl;

    std::vector<sim::Footprint> footprints;
    for (const sim::View& view : views) {
      footprints.push_back(sim::ViewFootprint(view, rays, &scene, max_distance));
    }
    const auto pairs = sim::OverlapPairs(views, footprints, o.overlap);
    sim::WritePairs(views, pairs, o.output + "/truth_pairs.txt");
    sim::WriteTruthModel(views, o.camera, o.plan.NumCameras(), truth_dir);
    WriteSummary(o.output + "/survey.txt", argc, argv);
    std::cout << "Truth: " << pairs.size() << " overlapping pairs ("
              << 2.0 * pairs.size() / views.size() << " per image)" << std::endl;
    RenderAll(o, scene, rays, views, image_dir);
  } catch (const std::exception& e) {
    std::cerr << "ERROR: " << e.what() << std::endl;
    return EXIT_FAILURE;
  }
  return EXIT_SUCCESS;
}
