// Writing a command's models into output_path/0, 1, ... so that each numbered
// folder is always a complete model: the new models are written and checked
// in a staging folder inside output_path first, then swapped into place.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "base/reconstruction.h"

namespace colmap_ext {

// Writes `model` in COLMAP's binary format into `folder` (created), checks
// each file's size against what the format needs (COLMAP's writers do not
// report a full disk) and syncs it. Throws std::runtime_error naming the file.
void WriteCheckedModel(const colmap::Reconstruction& model,
                       const std::string& folder);

// The staging folder inside output_path (a killed run may leave it behind).
std::string StagingFolder(const std::string& output_path);

// True for output_path/N holding a COLMAP model and nothing else: its
// cameras, images and points3D files (binary or text), a project.ini and a
// georeference.txt.
bool IsModelFolder(const std::string& path);

// True when `path` does not exist, or is a file that `command`'s summary,
// quality report or project.ini wrote (it names the command near its start).
bool IsOwnFileOrMissing(const std::string& path, const std::string& command);

// True for the names a run writes in output_path: N (a model), summary.json,
// report.html.
bool IsOutputName(const std::string& name);

// What output_path holds under the names a run writes there (N/,
// summary.json, report.html; `skip` -- the workspace -- aside): true when it
// holds an earlier run's models or files, which a run with --overwrite 1
// replaces. Throws std::runtime_error naming the entry when one of those
// names holds something parallel_mapper did not write (a folder that is no
// model or holds other files beside one, a foreign summary.json): no option
// replaces it. Other entries are left alone.
bool HoldsEarlierOutput(const std::string& output_path, const std::string& skip);

// Writes models[i] to output_path/i in COLMAP's binary format, plus what
// `write_extra(folder)` writes there (e.g. project.ini). Each is written to
// the staging folder, its files' sizes checked against what the format needs
// (COLMAP's writers do not report a full disk) and synced; only then is each
// swapped with output_path/i in one rename (RENAME_EXCHANGE), and old model
// folders beyond models.size() are removed. Throws std::runtime_error naming
// the problem; until the swaps begin, output_path is untouched.
void WriteModelsAtomically(
    const std::string& output_path,
    const std::vector<colmap::Reconstruction>& models,
    const std::function<void(const std::string& folder)>& write_extra);

}  // namespace colmap_ext
