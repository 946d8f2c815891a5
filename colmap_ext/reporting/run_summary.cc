#include "colmap_ext/reporting/run_summary.h"

#include <algorithm>
#include <iostream>
#include <numeric>

#include "colmap_ext/files/atomic_file.h"
#include "colmap_ext/reporting/json_writer.h"

namespace colmap_ext {
namespace {

template <typename T>
void WriteArray(JsonWriter* json, const std::string& key,
                const std::vector<T>& values) {
  json->Key(key).BeginArray();
  for (const T& value : values) json->Value(value);
  json->EndArray();
}

void WriteRetrieval(const MatcherSummary& s, JsonWriter* json) {
  const auto& kept = s.pairs_per_image;
  json->Key("retrieval").BeginObject();
  json->Field("codebook_words", s.num_codebook_words)
      .Field("codebook_read", s.codebook_read)
      .Field("descriptor_dimension", s.descriptor_dimension)
      .Field("pca", s.pca)
      .Field("index", s.index)
      .Field("pairs", s.num_retrieved_pairs)
      .Field("pairs_per_image",
             s.num_images > 0 ? 2.0 * s.num_retrieved_pairs / s.num_images : 0.0)
      .Field("retrieved_per_image_min",
             kept.empty() ? 0 : *std::min_element(kept.begin(), kept.end()))
      .Field("retrieved_per_image_max",
             kept.empty() ? 0 : *std::max_element(kept.begin(), kept.end()))
      .Field("retrieved_per_image_mean",
             kept.empty() ? 0.0
                          : std::accumulate(kept.begin(), kept.end(), 0.0) /
                                kept.size());
  // The neighbours each image kept as a query (the adaptive cut), in the
  // database's image order; a pair counts once, in `pairs`.
  WriteArray(json, "retrieved_per_image", kept);
  json->Key("similarity_curves").BeginArray();
  for (const auto& curve : s.similarity_curves) {
    json->BeginObject()
        .Field("image", curve.image)
        .Field("fit_a", curve.fit_a)
        .Field("fit_b", curve.fit_b)
        .Field("cut", curve.cut)
        .Field("kept", curve.kept);
    WriteArray(json, "scores", curve.scores);
    json->EndObject();
  }
  json->EndArray();
  if (s.priors) {
    const auto& p = *s.priors;
    json->Key("priors").BeginObject()
        .Field("gated", p.active)
        .Field("usable", p.num_usable)
        .Field("missing", p.num_missing)
        .Field("shared", p.num_shared)
        .Field("outliers", p.num_outliers)
        .Field("rig", p.num_rig)
        .Field("median_spacing", p.median_spacing)
        .Field("veto_spacings", p.veto_spacings)
        .EndObject();
  }
  const auto& t = s.retrieval_seconds;
  json->Key("seconds").BeginObject()
      .Field("read", t.read_seconds)
      .Field("codebook", t.codebook_seconds)
      .Field("vlad", t.vlad_seconds)
      .Field("index", t.index_seconds)
      .Field("search", t.search_seconds)
      .EndObject();
  json->EndObject();
}

void WriteStage(const MatchingStageFigures& stage, JsonWriter* json) {
  json->BeginObject()
      .Field("name", stage.name)
      .Field("pairs", stage.pairs.num_pairs)
      .Field("already_matched", stage.pairs.num_already_matched)
      .Field("matched_now", stage.pairs.num_matched)
      .Field("verified", stage.pairs.num_verified)
      .Field("interrupted", stage.pairs.interrupted)
      .Field("seconds", stage.seconds);
  WriteArray(json, "blocks_per_rank", stage.pairs.blocks_per_rank);
  if (const auto& pretest = stage.pairs.pretest) {
    json->Key("pretest")
        .BeginObject()
        .Field("candidates", pretest->num_pairs)
        .Field("tested", pretest->num_tested)
        .Field("passed", pretest->num_passed)
        .Field("interrupted", pretest->interrupted)
        .Field("seconds", pretest->seconds)
        .EndObject();
  }
  json->EndObject();
}

void WriteClusters(const MapperSummary& s, JsonWriter* json) {
  const auto& report = *s.report;
  json->Key("clusters").BeginArray();
  for (size_t c = 0; c < report.clusters.size(); ++c) {
    const auto& stats = report.clusters[c];
    const bool mpi = c < s.cluster_origins.size();
    const bool reused =
        mpi ? s.cluster_origins[c].reused
            : std::count(report.clusters_reused.begin(),
                         report.clusters_reused.end(), static_cast<int>(c)) > 0;
    json->BeginObject()
        .Field("index", c)
        .Field("images", stats.num_images)
        .Field("registered", stats.num_registered)
        .Field("points", stats.num_points)
        .Field("models", stats.num_models)
        .Field("mean_reprojection_error", stats.mean_reprojection_error)
        .Field("seconds", stats.seconds)
        .Field("reused", reused);
    if (mpi) json->Field("rank", s.cluster_origins[c].rank);
    WriteArray(json, "core_images", stats.core_images);
    WriteArray(json, "overlap_images", stats.overlap_images);
    json->EndObject();
  }
  json->EndArray();
}

void WriteMerges(const parallel_sfm::ParallelMapperReport& report,
                 JsonWriter* json) {
  json->Key("merges").BeginArray();
  for (const auto& merge : report.merges) {
    json->BeginObject()
        .Field("model_a", merge.model_a)
        .Field("model_b", merge.model_b)
        .Field("common_points", merge.num_common)
        .Field("inliers", merge.num_inliers)
        .Field("relative_rms", merge.relative_rms)
        .Field("success", merge.success)
        .Field("by_priors", merge.by_priors)
        .Field("sim3_displacement_m", merge.sim3_displacement)
        .Field("common_images_apart_m", merge.common_distance)
        .Field("reason", merge.reason)
        .Field("points_a", merge.points_a)
        .Field("points_b", merge.points_b)
        .Field("points_kept", merge.counts.kept)
        .Field("points_fused", merge.counts.fused)
        .Field("points_dropped_conflicting", merge.counts.conflicting)
        .Field("points_after", merge.points_after)
        .EndObject();
  }
  json->EndArray();
}

// The priors read and the decision; the origin of the models' frame.
void WriteGeoreference(const MapperSummary& s, JsonWriter* json) {
  if (s.priors == nullptr) return;
  const MappingPriors& p = *s.priors;
  json->Key("georeference").BeginObject()
      .Field("georeferenced", p.Used())
      .Field("decision", p.decision)
      .Field("images_with_usable_prior", p.counts.num_usable)
      .Field("images_without_prior", p.counts.num_missing)
      .Field("images_at_shared_placeholder", p.counts.num_shared)
      .Field("images_far_from_all_others", p.counts.num_outliers);
  if (p.Used() && p.origin) {
    json->Key("frame").BeginObject()
        .Field("axes", "ENU")
        .Field("units", "metres")
        .Field("origin_latitude", p.origin->latitude)
        .Field("origin_longitude", p.origin->longitude)
        .Field("origin_height", p.origin->height)
        .EndObject();
  }
  json->EndObject();
}

// One model's camera centres against their priors (m, no alignment).
void WritePriorFit(const parallel_sfm::PriorFit& fit, JsonWriter* json) {
  json->Key("priors").BeginObject()
      .Field("georeferenced", fit.georeferenced)
      .Field("collinear", fit.collinear)
      .Field("registered", fit.num_registered)
      .Field("with_prior", fit.num_priors)
      .Field("rejected", fit.num_rejected)
      .Field("rejected_share",
             fit.num_priors > 0 ? static_cast<double>(fit.num_rejected) /
                                      static_cast<double>(fit.num_priors)
                                : 0.0)
      .Field("rms_horizontal", fit.rms_horizontal)
      .Field("rms_height", fit.rms_height);
  json->Key("residuals").BeginArray();
  for (const auto& r : fit.residuals) {
    json->BeginObject()
        .Field("image", r.image_name)
        .Field("east", r.offset.x())
        .Field("north", r.offset.y())
        .Field("up", r.offset.z())
        .Field("rejected", r.rejected)
        .EndObject();
  }
  json->EndArray();
  json->EndObject();
}

void WriteModels(const MapperSummary& s, JsonWriter* json) {
  const auto& report = *s.report;
  json->Key("models").BeginArray();
  for (size_t i = 0; i < s.models->size(); ++i) {
    const colmap::Reconstruction& model = (*s.models)[i];
    json->BeginObject()
        .Field("registered", model.NumRegImages())
        .Field("points", model.NumPoints3D())
        .Field("observations", model.ComputeNumObservations())
        .Field("mean_track_length", model.ComputeMeanTrackLength())
        .Field("mean_reprojection_error", model.ComputeMeanReprojectionError());
    if (i < report.refinements.size()) {
      const auto& r = report.refinements[i];
      json->Key("final_refinement").BeginObject()
          .Field("schedule", r.colmap_refinement ? "colmap" : "tie_points")
          .Field("tie_adjustment",
                 parallel_sfm::TieAdjustmentText(r.tie_adjustment.outcome))
          .Field("iterations", r.tie_adjustment.iterations)
          .Field("tie_rounds", r.tie_rounds)
          .Field("all_points_adjustment",
                 r.all_points_rounds == 0
                     ? "not run"
                     : parallel_sfm::TieAdjustmentText(
                           r.all_points_adjustment.outcome))
          .Field("all_points_rounds", r.all_points_rounds)
          .Field("all_points_iterations", r.all_points_adjustment.iterations)
          .Field("points_before", r.num_points_before)
          .Field("tie_points", r.num_tie_points)
          .Field("points_after", r.num_points_after)
          .Field("reprojection_error_before", r.reproj_error_before)
          .Field("reprojection_error_after", r.reproj_error_after)
          .Field("points_dropped_reprojection", r.points_dropped_reprojection)
          .Field("points_dropped_angle", r.points_dropped_angle)
          .Field("point_passes", r.point_passes)
          .Field("point_passes_not_converged", r.point_passes_not_converged)
          .Field("camera_shift_rms", r.camera_shift_rms)
          .Field("camera_shift_max", r.camera_shift_max)
          .Field("seconds", r.seconds);
      json->Key("steps").BeginArray();
      for (const auto& step : r.steps) {
        json->BeginObject()
            .Field("name", step.name)
            .Field("points", step.num_points)
            .Field("observations", step.num_observations)
            .Field("mean_track_length", step.mean_track_length)
            .Field("mean_reprojection_error", step.reproj_error)
            .Field("seconds", step.seconds)
            .EndObject();
      }
      json->EndArray();
      json->EndObject();
    }
    if (i < report.prior_fits.size()) WritePriorFit(report.prior_fits[i], json);
    json->EndObject();
  }
  json->EndArray();
}

}  // namespace

std::string MatcherSummaryJson(const MatcherSummary& s) {
  JsonWriter json;
  json.BeginObject()
      .Field("command", "vlad_hnsw_matcher")
      .Field("complete", s.complete)
      .Field("images", s.num_images);
  WriteArray(&json, "images_skipped", s.images_skipped);
  WriteRetrieval(s, &json);
  json.Field("ranks", s.num_ranks);
  json.Key("stages").BeginArray();
  for (const auto& stage : s.stages) WriteStage(stage, &json);
  json.EndArray();
  json.Field("seconds", s.seconds).EndObject();
  return json.Text();
}

std::string MapperSummaryJson(const MapperSummary& s) {
  const auto& report = *s.report;
  JsonWriter json;
  json.BeginObject()
      .Field("command", "parallel_mapper")
      .Field("images", s.num_images)
      .Field("view_graph_edges", s.num_edges)
      .Field("ranks", s.num_ranks)
      .Field("partition_reused", report.partition_reused);
  json.Key("cuts").BeginArray();
  for (const auto& cut : report.partition.cuts) {
    json.BeginObject().Field("ncut", cut.ncut);
    WriteArray(&json, "sizes", cut.sizes);
    json.EndObject();
  }
  json.EndArray();
  WriteClusters(s, &json);
  WriteMerges(report, &json);
  WriteGeoreference(s, &json);
  WriteModels(s, &json);
  WriteArray(&json, "images_left_out", report.images_left_out);
  json.Key("seconds").BeginObject()
      .Field("partition", report.partition_seconds)
      .Field("cluster_mapping", report.mapping_seconds)
      .Field("merge", report.merge_seconds)
      .Field("final_refinement", report.refinement_seconds)
      .Field("total", s.seconds)
      .EndObject();
  json.EndObject();
  return json.Text();
}

void WriteSummaryFile(const std::string& path, const std::string& json) {
  WriteFileAtomically(path, [&](std::ostream& file) { file << json; });
  std::cout << "Summary: written to " << path << std::endl;
}

}  // namespace colmap_ext
