#include "colmap_ext/options/parallel_mapper_options.h"

#include <iostream>

#include "colmap_ext/commands/command_util.h"
#include "colmap_ext/options/mode_option.h"

namespace colmap_ext {

using colmap::__CheckOptionImpl;
using colmap::__CheckOptionOpImpl;

bool ParallelMapperCommandOptions::Check() const {
  if (!OptionRule(!output_path.empty(),
                  "parallel_mapper needs --output_path, the folder for the "
                  "models (created when missing)")) {
    return false;
  }
  CHECK_OPTION_GE(lock_timeout, 0);
  if (stage != "all" && stage != "partition" && stage != "cluster" &&
      stage != "merge") {
    std::cerr << "ERROR: --ParallelMapping.stage '" << stage
              << "' is not one of: all, partition, cluster, merge" << std::endl;
    return false;
  }
  if (!OptionRule(stage != "cluster" || cluster_index >= 0,
                  "--ParallelMapping.stage cluster maps one cluster: pass "
                  "--ParallelMapping.cluster_index K (0 to the number of "
                  "clusters - 1, as the partition stage printed)")) {
    return false;
  }
  return mapper.Check();
}

namespace {

// Options that act after the stored stages of the workspace (the partition,
// the cluster models): a rerun that changes only these reuses them.
constexpr OptionScope kLater = OptionScope::kLaterStages;

void AddGraphAndPartitionOptions(OptionRegistry* m,
                                 ParallelMapperCommandOptions* command) {
  parallel_sfm::ParallelMapperOptions* o = &command->mapper;
  m->AddDefaultOption("ParallelMapping.min_num_inliers",
                      &o->view_graph.min_num_inliers,
                      "verified inliers for a view-graph edge (paper: 15)");
  m->AddDefaultOption("ParallelMapping.inlier_weight_ratio",
                      &o->view_graph.inlier_weight_ratio,
                      "R of Eq. 5, share of the inlier term, [0, 1]");
  m->AddDefaultOption("ParallelMapping.max_cluster_size",
                      &o->partition.max_cluster_size,
                      "images per cluster before overlap, >= 2");
  m->AddDefaultOption("ParallelMapping.image_overlap",
                      &o->partition.image_overlap,
                      "strongest outside images added to each cluster");
  m->AddDefaultOption("ParallelMapping.min_cluster_size",
                      &o->partition.min_cluster_size,
                      "smaller parts are cut for the workers down to this, >= 2");
  m->AddDefaultOption("ParallelMapping.partition_method",
                      &command->partition_method,
                      "spectral (Spectra normalized cut) or metis");
}

void AddMappingAndMergeOptions(OptionRegistry* m,
                               ParallelMapperCommandOptions* command) {
  parallel_sfm::ParallelMapperOptions* o = &command->mapper;
  m->AddDefaultOption("ParallelMapping.num_workers", &o->mapping.num_workers,
                      "clusters mapped at once; -1: min(clusters, cores, 8)",
                      kLater);
  m->AddDefaultOption("ParallelMapping.init_num_trials",
                      &o->mapping.init_num_trials,
                      "initialisation trials per cluster");
  m->AddDefaultOption("ParallelMapping.cluster_ba_schedule",
                      &command->cluster_ba_schedule,
                      "clusters' BAs: light (fewer) or colmap (Mapper.*)");
  m->AddDefaultOption(
      "ParallelMapping.merge_min_common_points", &o->merge.min_common_points,
      "common 3D points needed to merge two models, >= 3", kLater);
  m->AddDefaultOption(
      "ParallelMapping.merge_min_inlier_ratio", &o->merge.min_inlier_ratio,
      "share of common points that must be Sim3 inliers", kLater);
  m->AddDefaultOption(
      "ParallelMapping.merge_max_relative_error", &o->merge.max_relative_error,
      "Sim3 RANSAC threshold relative to the model radius", kLater);
}

void AddRefinementOptions(OptionRegistry* m,
                          parallel_sfm::ParallelMapperOptions* o) {
  auto& r = o->refinement;
  m->AddDefaultOption("ParallelMapping.global_ba", &r.enabled,
                      "final global BA on tie points (0 to skip)", kLater);
  m->AddDefaultOption(
      "ParallelMapping.global_ba_all_points", &r.all_points,
      "COLMAP's refinement on all points after the tie-point BA",
      kLater);
  m->AddDefaultOption("ParallelMapping.ba_cauchy_scale", &r.cauchy_scale,
                      "final BAs: Cauchy loss scale (px); 0: squared", kLater);
  m->AddDefaultOption("ParallelMapping.ba_function_tolerance",
                      &r.function_tolerance,
                      "final BAs stop below this relative cost change", kLater);
  m->AddDefaultOption("ParallelMapping.ba_max_images_direct_solver",
                      &r.max_images_direct_solver,
                      "final BAs: direct sparse solver up to this many images",
                      kLater);
  m->AddDefaultOption("ParallelMapping.colmap_refinement_max_images",
                      &r.colmap_refinement_max_images,
                      "models up to this many images: COLMAP's squared "
                      "all-points refinement instead; 0: none",
                      kLater);
  m->AddDefaultOption("ParallelMapping.prior_position_std",
                      &o->georeference.prior_position_std,
                      "GPS priors: east / north std. dev. (m; RTK: 0.05)",
                      kLater);
  m->AddDefaultOption("ParallelMapping.prior_height_std",
                      &o->georeference.prior_height_std,
                      "GPS priors: height std. dev. (m; RTK: 0.1)", kLater);
  m->AddDefaultOption("ParallelMapping.tie_min_track_length",
                      &r.tie_points.min_track_length,
                      "tie points: min track length, >= 2", kLater);
  m->AddDefaultOption("ParallelMapping.tie_grid_size", &r.tie_points.grid_size,
                      "tie points: grid cells per image side", kLater);
  m->AddDefaultOption("ParallelMapping.tie_max_points_per_image",
                      &r.tie_points.max_points_per_image,
                      "tie points: cap per image", kLater);
  m->AddDefaultOption("ParallelMapping.tie_min_points_per_image",
                      &r.tie_points.min_points_per_image,
                      "tie points: at least this many per image, over the cap",
                      kLater);
}

}  // namespace

void AddParallelMapperOptions(OptionRegistry* manager,
                              ParallelMapperCommandOptions* options) {
  manager->AddRequiredOption("output_path", &options->output_path,
                             "folder for the models 0/, 1/, ...", kLater);
  manager->AddDefaultOption("overwrite", &options->overwrite,
                            "write into a non-empty output_path", kLater);
  manager->AddDefaultOption("ParallelMapping.stage", &options->stage,
                            "all, or one stage: partition, cluster, merge",
                            kLater);
  manager->AddDefaultOption("ParallelMapping.cluster_index",
                            &options->cluster_index,
                            "stage cluster: which cluster, from 0", kLater);
  manager->AddDefaultOption("ParallelMapping.workspace_path",
                            &options->workspace_path,
                            "finished stages kept for a rerun; empty: "
                            "output_path/workspace",
                            kLater);
  manager->AddDefaultOption(
      "ParallelMapping.lock_timeout", &options->lock_timeout,
      "seconds to wait for another process's lock", kLater);
  manager->AddDefaultOption("ParallelMapping.write_report",
                            &options->write_report,
                            "write the HTML quality report", kLater);
  manager->AddDefaultOption(
      "ParallelMapping.report_path", &options->report_path,
      "folder of report.html; empty: output_path", kLater);
  manager->AddDefaultOption(
      "ParallelMapping.georeference", &options->georeference,
      "models in metres from GPS priors: auto (half have one), on, off",
      kLater);
  AddGraphAndPartitionOptions(manager, options);
  AddMappingAndMergeOptions(manager, options);
  AddRefinementOptions(manager, &options->mapper);
}

bool ParseModes(ParallelMapperCommandOptions* options) {
  using parallel_sfm::ClusterBundleSchedule;
  using parallel_sfm::PartitionMethod;
  return ParseMode<PartitionMethod>("ParallelMapping.partition_method",
                                    options->partition_method,
                                    {{"spectral", PartitionMethod::kSpectral},
                                     {"metis", PartitionMethod::kMetis}},
                                    &options->mapper.partition.method) &&
         ParseMode<ClusterBundleSchedule>(
             "ParallelMapping.cluster_ba_schedule",
             options->cluster_ba_schedule,
             {{"light", ClusterBundleSchedule::kLight},
              {"colmap", ClusterBundleSchedule::kColmap}},
             &options->mapper.mapping.ba_schedule) &&
         ParseMode<retrieval::PriorUse>("ParallelMapping.georeference",
                                        options->georeference,
                                        {{"auto", retrieval::PriorUse::kAuto},
                                         {"on", retrieval::PriorUse::kOn},
                                         {"off", retrieval::PriorUse::kOff}},
                                        &options->georeference_mode);
}

}  // namespace colmap_ext
