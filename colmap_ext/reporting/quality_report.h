// The HTML quality reports of both commands (tools/quality_report.py, run
// with the python3 on PATH, found relative to the running binary: installed,
// PREFIX/bin/colmap reads PREFIX/share/colmap_ext/quality_report.py; in the
// build tree, build/colmap reads the copy in build/share/colmap_ext/): a
// self-contained page next to the command's summary.json, from the database,
// that summary and (mapper) the models. A report that cannot be made is a
// WARNING, not a failed run: the matches and models are what the user
// waited for.
#pragma once

#include <string>
#include <vector>

namespace colmap_ext {

// Runs `quality_report.py ARGS...` (see its usage: matcher | mapper | model);
// false, after a WARNING naming the command to rerun by hand, on failure.
bool WriteQualityReport(const std::vector<std::string>& args);

// Before the run: throws std::runtime_error naming `option` when `folder`
// holds a summary.json or report.html (and, with `with_project_ini`, a
// project.ini) that `command` did not write (the report would replace it).
void CheckReportFolder(const std::string& folder, const std::string& option,
                       const std::string& command, bool with_project_ini = false);

// The report script this binary runs (see the top of this file).
std::string QualityReportTool();

}  // namespace colmap_ext
