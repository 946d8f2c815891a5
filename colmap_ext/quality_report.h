// The HTML quality reports of both commands (tools/quality_report.py, run
// with the python3 on PATH; the script's path is fixed at build time): a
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
// holds a summary.json or report.html that `command` did not write (the
// report would replace it).
void CheckReportFolder(const std::string& folder, const std::string& option,
                       const std::string& command);

// The report script this build runs.
std::string QualityReportTool();

}  // namespace colmap_ext
