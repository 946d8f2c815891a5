#include "parallel_sfm/parallel_mapper.h"

#include <iostream>
#include <memory>
#include <mutex>
#include <set>
#include <tuple>
#include <stdexcept>
#include <unordered_set>

#include "base/database.h"
#include "base/database_cache.h"
#include "common/progress.h"
#include "parallel_sfm/refinement_log.h"
#include "util/misc.h"
#include "util/timer.h"

namespace colmap_ext {
namespace parallel_sfm {

bool ParallelMapperOptions::Check() const {
  return view_graph.Check() && partition.Check() && mapping.Check() &&
         merge.Check() && refinement.Check() && georeference.Check();
}

namespace {

// Images, registered, points, reprojection error (over all observations of
// its models) and time of one mapped cluster.
ParallelMapperReport::ClusterStats StatsOf(const ClusterModels& result) {
  ParallelMapperReport::ClusterStats stats;
  stats.num_images = result.num_images;
  stats.num_models = result.models.size();
  stats.seconds = result.seconds;
  double error_sum = 0;
  size_t num_observations = 0;
  for (const auto& model : result.models) {
    stats.num_registered += model.NumRegImages();
    stats.num_points += model.NumPoints3D();
    const size_t n = model.ComputeNumObservations();
    error_sum += model.ComputeMeanReprojectionError() * n;
    num_observations += n;
  }
  stats.mean_reprojection_error =
      num_observations > 0 ? error_sum / num_observations : 0;
  return stats;
}

}  // namespace

ParallelMapper::ParallelMapper(
    const ParallelMapperOptions& options,
    const colmap::IncrementalMapperOptions& mapper_options,
    std::string image_path, std::string database_path,
    std::vector<std::string> image_names, StopCallback stop,
    StageStore* store)
    : options_(options),
      mapper_options_(mapper_options),
      image_path_(std::move(image_path)),
      database_path_(std::move(database_path)),
      image_names_(std::move(image_names)),
      stop_(std::move(stop)),
      store_(store) {
  CHECK(options_.Check());
}

void ParallelMapper::CheckStop() const { ThrowIfStopped(stop_); }

void ParallelMapper::SetPositionPriors(
    std::unordered_map<std::string, Eigen::Vector3d> positions) {
  priors_ = PositionPriors::WithOptions(std::move(positions), options_.georeference);
}

std::vector<colmap::Reconstruction> ParallelMapper::Run(const ViewGraph& graph) {
  const std::vector<Cluster> clusters = PartitionScene(graph);
  std::vector<colmap::Reconstruction> models = MergeModels(MapClusters(clusters));
  RefineModels(&models);
  ListImagesLeftOut(models);
  return models;
}

size_t ParallelMapper::RunPartitionStage(const ViewGraph& graph) {
  CHECK_NOTNULL(store_);
  return PartitionScene(graph).size();
}

ParallelMapper::ClusterStageResult ParallelMapper::RunClusterStage(
    const int index) {
  CHECK_NOTNULL(store_);
  const std::optional<std::vector<Cluster>> clusters = store_->LoadPartition();
  if (!clusters) {
    throw std::runtime_error(
        "the workspace has no partition of these inputs; run the partition "
        "stage first (--ParallelMapping.stage partition)");
  }
  if (index < 0 || static_cast<size_t>(index) >= clusters->size()) {
    throw std::runtime_error(
        "cluster_index " + std::to_string(index) + " is beyond the partition's " +
        std::to_string(clusters->size()) + " clusters (0 to " +
        std::to_string(clusters->size() - 1) + ")");
  }
  colmap::PrintHeading1("Mapping cluster " + std::to_string(index + 1) + " of " +
                        std::to_string(clusters->size()));
  ClusterStageResult stage;
  std::optional<ClusterModels> result = store_->LoadCluster(index);
  stage.reused = result.has_value();
  if (stage.reused) {
    std::cout << "  Cluster " << index + 1 << ": reused from the workspace"
              << std::endl;
  } else {
    std::set<std::string> names;
    for (const int v : (*clusters)[index].images) names.insert(image_names_[v]);
    std::vector<ClusterModels> mapped = parallel_sfm::MapEachCluster(
        options_.mapping, mapper_options_, image_path_, database_path_, {names},
        stop_, [this, index](int, const ClusterModels& r) {
          store_->SaveCluster(index, r);
        });
    CheckStop();
    result = std::move(mapped[0]);
  }
  stage.stats = StatsOf(*result);
  if (!stage.reused) {
    std::cout << "  Cluster " << index + 1 << ": " << stage.stats.num_images
              << " images, " << stage.stats.num_registered << " registered in "
              << stage.stats.num_models << " model(s), " << stage.stats.seconds
              << "s" << std::endl;
  }
  return stage;
}

std::vector<Cluster> ParallelMapper::PartitionScene(const ViewGraph& graph) {
  colmap::Timer timer;
  timer.Start();
  colmap::PrintHeading1("Partitioning the view graph (normalized cut)");
  std::optional<std::vector<Cluster>> stored =
      store_ ? store_->LoadPartition() : std::nullopt;
  std::vector<Cluster> clusters;
  if (stored) {
    clusters = std::move(*stored);
    report_.partition_reused = true;
    std::cout << "  Reused the partition of an earlier run" << std::endl;
  } else {
    ScenePartitioner partitioner(options_.partition);
    clusters = partitioner.Partition(graph);
    report_.partition = partitioner.Summary();
    if (store_) store_->SavePartition(clusters);
  }
  for (const auto& cut : report_.partition.cuts) {
    std::cout << "  Cut into " << colmap::VectorToCSV(cut.sizes)
              << colmap::StringPrintf(" images, Ncut %.4f", cut.ncut) << std::endl;
  }
  // A disconnected view graph is mapped part by part (a model each).
  for (size_t i = 0; i < clusters.size(); ++i) {
    std::cout << colmap::StringPrintf(
                     "  Cluster %zu: %zu images (%zu core + %zu overlap), "
                     "connected part %d of the view graph",
                     i + 1, clusters[i].images.size(),
                     clusters[i].core_images.size(),
                     clusters[i].images.size() - clusters[i].core_images.size(),
                     clusters[i].component + 1)
              << std::endl;
  }
  report_.partition_seconds = timer.ElapsedSeconds();
  CheckStop();
  return clusters;
}

std::vector<colmap::Reconstruction> ParallelMapper::MapClusters(
    const std::vector<Cluster>& clusters) {
  colmap::Timer timer;
  timer.Start();
  colmap::PrintHeading1("Mapping the clusters in parallel");
  std::vector<ClusterModels> results = MapOrReuseClusters(clusters);
  CheckStop();
  std::vector<colmap::Reconstruction> models;
  for (size_t c = 0; c < results.size(); ++c) {
    ClusterModels& result = results[c];
    ParallelMapperReport::ClusterStats stats = StatsOf(result);
    const std::set<int> core(clusters[c].core_images.begin(),
                             clusters[c].core_images.end());
    for (const int v : clusters[c].images) {
      (core.count(v) ? stats.core_images : stats.overlap_images)
          .push_back(image_names_[v]);
    }
    for (colmap::Reconstruction& model : result.models) {
      models.push_back(std::move(model));
    }
    report_.clusters.push_back(stats);
  }
  for (size_t i = 0; i < report_.clusters.size(); ++i) {
    const auto& s = report_.clusters[i];
    std::cout << colmap::StringPrintf(
                     "  Cluster %zu: %zu images, %zu registered in %zu model(s), "
                     "%zu points, %.1fs%s",
                     i + 1, s.num_images, s.num_registered, s.num_models,
                     s.num_points, s.seconds,
                     s.num_models == 0 ? "  -- FAILED to reconstruct" : "")
              << std::endl;
  }
  report_.mapping_seconds = timer.ElapsedSeconds();
  return models;
}

// Clusters an earlier run finished come from the store; the others are
// mapped, and each is stored as soon as it is done.
std::vector<ClusterModels> ParallelMapper::MapOrReuseClusters(
    const std::vector<Cluster>& clusters) {
  std::vector<ClusterModels> results(clusters.size());
  std::vector<int> todo;
  std::vector<std::set<std::string>> names;
  for (size_t i = 0; i < clusters.size(); ++i) {
    std::optional<ClusterModels> stored =
        store_ ? store_->LoadCluster(static_cast<int>(i)) : std::nullopt;
    if (stored) {
      results[i] = std::move(*stored);
      report_.clusters_reused.push_back(static_cast<int>(i));
      std::cout << "  Cluster " << i + 1 << ": reused from the workspace"
                << std::endl;
      continue;
    }
    todo.push_back(static_cast<int>(i));
    names.emplace_back();
    for (const int v : clusters[i].images) names.back().insert(image_names_[v]);
  }
  // Each cluster is stored, and its line printed, as soon as it is done: the
  // time left is the images mapped so far at the rate so far.
  size_t images_total = 0;
  for (const auto& cluster_names : names) images_total += cluster_names.size();
  ProgressMeter progress(todo.size(), images_total);
  std::mutex progress_mutex;
  const ClusterDoneCallback done = [&](const int k, const ClusterModels& result) {
    if (store_) store_->SaveCluster(todo[k], result);
    const ParallelMapperReport::ClusterStats stats = StatsOf(result);
    std::lock_guard<std::mutex> lock(progress_mutex);
    progress.Finish(names[k].size());
    // One write, so that the mapping threads' own output cannot split it.
    std::cout << colmap::StringPrintf(
                     "  Cluster %d mapped %s: %zu images, %zu registered, "
                     "%zu points in %.1fs; ",
                     todo[k] + 1, progress.Count().c_str(), stats.num_images,
                     stats.num_registered, stats.num_points, stats.seconds) +
                     progress.Text() + "\n"
              << std::flush;
  };
  std::vector<ClusterModels> mapped =
      parallel_sfm::MapEachCluster(options_.mapping, mapper_options_, image_path_,
                                database_path_, names, stop_, done);
  for (size_t k = 0; k < todo.size(); ++k) {
    // The merge takes each cluster as the store gives it back, as a resumed
    // run, a batch job's merge stage and an MPI run do: a model read from
    // disk iterates its points in another order than the one built in
    // memory, and the merge and refinement (Sim3 samples, tie-point ties,
    // BA sums) would then make a slightly different model (a few points
    // more or fewer). One run, resumed or not, one model.
    std::optional<ClusterModels> stored =
        store_ ? store_->LoadCluster(todo[k]) : std::nullopt;
    results[todo[k]] = stored ? std::move(*stored) : std::move(mapped[k]);
  }
  return results;
}

std::vector<colmap::Reconstruction> ParallelMapper::MergeModels(
    std::vector<colmap::Reconstruction> models) {
  colmap::Timer timer;
  timer.Start();
  colmap::PrintHeading1("Merging the cluster models");
  // In the priors' frame before the merge, so that every merge joins two
  // metric models (those with fewer than 3 priors join as they are).
  PriorFrames frames;
  // Two models in the priors' frame may disagree by what the priors' own
  // errors allow: 3 standard deviations (3D).
  frames.tolerance = 3 * priors_.std_dev.norm();
  if (!priors_.Empty()) {
    for (size_t i = 0; i < models.size(); ++i) {
      const PriorFit fit = AlignToPriors(priors_, &models[i]);
      frames.georeferenced.push_back(fit.georeferenced);
      std::cout << colmap::StringPrintf(
                       "  Model %zu: %s (%zu of %zu registered images with a "
                       "prior, %zu rejected)",
                       i + 1,
                       fit.georeferenced ? "aligned to the priors"
                                         : "too few priors to align",
                       fit.num_priors, fit.num_registered, fit.num_rejected)
                << std::endl;
    }
  }
  ModelMerger merger(options_.merge);
  std::vector<colmap::Reconstruction> merged = merger.Merge(
      std::move(models), stop_, priors_.Empty() ? nullptr : &frames);
  CheckStop();
  report_.merges = merger.Log();
  for (const MergeLogEntry& m : report_.merges) {
    std::cout << colmap::StringPrintf(
                     "  Merge model %d <- %d: %zu common points, %zu Sim3 "
                     "inliers, relative RMS %.4f: %s",
                     m.model_a + 1, m.model_b + 1, m.num_common, m.num_inliers,
                     m.relative_rms,
                     m.success && !m.by_priors ? "merged" : m.reason.c_str())
              << std::endl;
    if (!m.success) continue;
    std::cout << colmap::StringPrintf(
                     "    points %zu + %zu -> %zu: of the second model's, %zu kept, "
                     "%zu fused with the point of the same keypoints, %zu "
                     "dropped (they observe several points of the first)",
                     m.points_a, m.points_b, m.points_after, m.counts.kept,
                     m.counts.fused, m.counts.conflicting)
              << std::endl;
  }
  std::cout << "  => " << merged.size() << " model(s)" << std::endl;
  report_.merge_seconds = timer.ElapsedSeconds();
  return merged;
}

void ParallelMapper::RefineModels(std::vector<colmap::Reconstruction>* models) {
  if (!options_.refinement.enabled) {
    // The merged points, with the cameras as merged, only filtered as
    // COLMAP's mapper filters (the merge does not filter).
    for (colmap::Reconstruction& model : *models) {
      model.FilterAllPoints3D(mapper_options_.Mapper().filter_max_reproj_error,
                              mapper_options_.Mapper().filter_min_tri_angle);
      if (!priors_.Empty()) {
        report_.prior_fits.push_back(AlignToPriors(priors_, &model));
      }
    }
    return;
  }
  if (models->empty()) return;
  colmap::Timer timer;
  timer.Start();
  colmap::PrintHeading1("Final global bundle adjustment");
  colmap::DatabaseCache cache;
  {
    colmap::Database database(database_path_);
    cache.Load(database, static_cast<size_t>(mapper_options_.min_num_matches),
               mapper_options_.ignore_watermarks, {});
  }
  for (colmap::Reconstruction& model : *models) {
    CheckStop();
    if (!priors_.Empty()) {
      RefineGeoreferenced(cache, &model);
      continue;
    }
    const RefinementSummary s = RefineGlobally(
        options_.refinement, mapper_options_, cache, &model, RefinementLines(stop_),
        nullptr, Source());
    PrintRefinement(s, mapper_options_.Mapper(),
                    options_.refinement.colmap_refinement_max_images);
    report_.refinements.push_back(s);
  }
  report_.refinement_seconds = timer.ElapsedSeconds();
}

void ParallelMapper::RefineGeoreferenced(const colmap::DatabaseCache& cache,
                                         colmap::Reconstruction* model) {
  const PriorFit aligned = AlignToPriors(priors_, model);
  std::vector<std::string> rejected;
  for (const PriorResidual& r : aligned.residuals) {
    if (r.rejected) rejected.push_back(r.image_name);
  }
  std::cout << colmap::StringPrintf(
                   "  Priors: %zu of %zu registered images, %zu rejected by "
                   "the robust similarity; %s",
                   aligned.num_priors, aligned.num_registered,
                   aligned.num_rejected,
                   aligned.georeferenced
                       ? (aligned.collinear
                              ? "in their frame (on a line: the first pose held)"
                              : "in their frame, the BAs hold the centres to them")
                       : "too few to align: the model keeps COLMAP's frame")
            << std::endl;
  const ModelPriors model_priors = PriorsForRefinement(priors_, aligned);
  for (const auto& [in_bundle, axis, smooth, std_dev] :
       {std::make_tuple(model_priors.horizontal_in_bundle, "east-north",
                        aligned.smooth_horizontal, priors_.std_dev.x()),
        std::make_tuple(model_priors.height_in_bundle, "height",
                        aligned.smooth_height, priors_.std_dev.z())}) {
    if (in_bundle) continue;
    std::cout << colmap::StringPrintf(
                     "  Priors: their %s disagrees smoothly with the model "
                     "(%.2f m RMS over neighbouring images, more than its "
                     "%.2f m standard deviation): a drifting GPS; it sets the "
                     "frame only, it does not bend the model",
                     axis, smooth, std_dev)
              << std::endl;
  }
  const RefinementSummary s = RefineGlobally(
      options_.refinement, mapper_options_, cache, model, RefinementLines(stop_),
      aligned.georeferenced ? &model_priors : nullptr, Source());
  PrintRefinement(s, mapper_options_.Mapper(),
                  options_.refinement.colmap_refinement_max_images);
  report_.refinements.push_back(s);
  PriorFit fit = FinalPriorFit(priors_, *model, rejected);
  fit.georeferenced = aligned.georeferenced;
  fit.collinear = aligned.collinear;
  fit.scale = aligned.scale;
  fit.smooth_horizontal = aligned.smooth_horizontal;
  fit.smooth_height = aligned.smooth_height;
  fit.horizontal_in_bundle = model_priors.horizontal_in_bundle;
  fit.height_in_bundle = model_priors.height_in_bundle;
  std::cout << colmap::StringPrintf(
                   "  Camera centres to their accepted priors: RMS %.3f m "
                   "east-north, %.3f m height",
                   fit.rms_horizontal, fit.rms_height)
            << std::endl;
  report_.prior_fits.push_back(std::move(fit));
}

ModelSource ParallelMapper::Source() const {
  for (const MergeLogEntry& merge : report_.merges) {
    if (merge.success) return ModelSource::kMerged;
  }
  return ModelSource::kOneCluster;
}

void ParallelMapper::ListImagesLeftOut(
    const std::vector<colmap::Reconstruction>& models) {
  std::unordered_set<std::string> registered;
  for (const auto& model : models) {
    for (const colmap::image_t id : model.RegImageIds()) {
      registered.insert(model.Image(id).Name());
    }
  }
  for (const std::string& name : image_names_) {
    if (registered.count(name) == 0) report_.images_left_out.push_back(name);
  }
}

}  // namespace parallel_sfm
}  // namespace colmap_ext
