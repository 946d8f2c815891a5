#include "colmap_ext/commands/command_util.h"

#include <cstdlib>
#include <exception>
#include <iostream>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include <unistd.h>

#include "colmap_ext/files/atomic_file.h"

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

bool OptionRule(const bool holds, const std::string& message) {
  if (!holds) std::cerr << "ERROR: " << message << std::endl;
  return holds;
}

void WriteProjectIni(const colmap::OptionManager& manager,
                     const OptionRegistry& ours, const std::string& path,
                     const std::string& header) {
  // OptionManager::Write writes a file: a scratch one, read back, so that
  // `path` appears complete or not at all.
  namespace fs = std::filesystem;
  const fs::path scratch = fs::temp_directory_path() /
                           ("colmap_ext_options_" + std::to_string(getpid()) + ".ini");
  manager.Write(scratch.string());
  std::stringstream colmap_options;
  colmap_options << std::ifstream(scratch).rdbuf();
  std::error_code ignored;
  fs::remove(scratch, ignored);
  if (colmap_options.str().empty()) {
    throw std::runtime_error("cannot write COLMAP's options for " + path);
  }
  WriteFileAtomically(path, [&](std::ostream& file) {
    if (!header.empty()) file << header << "\n";
    file << colmap_options.str() << ours.IniSections();
  });
}

namespace {

std::mutex g_exit_note_mutex;
std::string g_exit_note;

void PrintExitNote() {
  std::lock_guard<std::mutex> lock(g_exit_note_mutex);
  if (!g_exit_note.empty()) std::cerr << "ERROR: " << g_exit_note << std::endl;
}

}  // namespace

ScopedExitNote::ScopedExitNote(std::string note) {
  static std::once_flag registered;
  std::call_once(registered, [] { std::atexit(PrintExitNote); });
  std::lock_guard<std::mutex> lock(g_exit_note_mutex);
  g_exit_note = std::move(note);
}

ScopedExitNote::~ScopedExitNote() {
  std::lock_guard<std::mutex> lock(g_exit_note_mutex);
  g_exit_note.clear();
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
