#include "colmap_ext/reporting/quality_report.h"

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "colmap_ext/mapping/model_output.h"

namespace colmap_ext {
namespace {

// 'text' for /bin/sh, quotes inside escaped.
std::string ShellQuoted(const std::string& text) {
  std::string quoted = "'";
  for (const char c : text) {
    if (c == '\'') {
      quoted += "'\\''";
    } else {
      quoted += c;
    }
  }
  return quoted + "'";
}

}  // namespace

void CheckReportFolder(const std::string& folder, const std::string& option,
                       const std::string& command, const bool with_project_ini) {
  std::vector<std::string> names = {"summary.json", "report.html"};
  if (with_project_ini) names.push_back("project.ini");
  for (const std::string& name : names) {
    const std::string path = (std::filesystem::path(folder) / name).string();
    if (!IsOwnFileOrMissing(path, command)) {
      throw std::runtime_error(option + " " + folder + " holds " + path +
                               ", which " + command + " did not write and its "
                               "report would replace; move it away or choose "
                               "another folder");
    }
  }
}

std::string QualityReportTool() {
  namespace fs = std::filesystem;
  std::error_code error;
  const fs::path dir = fs::read_symlink("/proc/self/exe", error).parent_path();
  const fs::path installed = dir / ".." / "share" / "colmap_ext" / "quality_report.py";
  const fs::path build_tree = dir / "share" / "colmap_ext" / "quality_report.py";
  for (const fs::path& candidate : {installed, build_tree}) {
    if (fs::is_regular_file(candidate, error)) {
      return candidate.lexically_normal().string();
    }
  }
  return installed.lexically_normal().string();  // the WARNING names it
}

bool WriteQualityReport(const std::vector<std::string>& args) {
  std::string command = "python3 " + ShellQuoted(QualityReportTool());
  for (const std::string& arg : args) command += " " + ShellQuoted(arg);
  std::cout << std::flush;
  const int status = std::system(command.c_str());
  if (status != 0) {
    std::cerr << "WARNING: the quality report could not be written (exit status "
              << status << "); the run's results are complete. To retry: "
              << command << std::endl;
    return false;
  }
  return true;
}

}  // namespace colmap_ext
