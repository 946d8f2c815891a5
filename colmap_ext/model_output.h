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

// True for output_path/N holding a COLMAP model.
bool IsModelFolder(const std::string& path);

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
