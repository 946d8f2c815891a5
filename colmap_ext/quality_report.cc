#include "colmap_ext/quality_report.h"

#include <cstdlib>
#include <iostream>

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

std::string QualityReportTool() { return COLMAP_EXT_REPORT_TOOL; }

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
