#include "colmap_ext/command_util.h"

#include <cstdlib>
#include <exception>
#include <iostream>

namespace colmap_ext {

bool ReportOptionCheck(const bool valid, const std::string& section,
                       const std::string& command) {
  if (!valid) {
    std::cerr << "ERROR: Invalid " << section
              << " options (see the failed check above; `colmap " << command
              << " -h` lists them)." << std::endl;
  }
  return valid;
}

int RunReportingErrors(const std::function<int()>& body) {
  try {
    return body();
  } catch (const std::exception& e) {
    std::cerr << "ERROR: " << e.what() << std::endl;
    return EXIT_FAILURE;
  }
}

}  // namespace colmap_ext
