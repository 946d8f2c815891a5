#include "colmap_ext/commands/command_util.h"

#include <cstdlib>
#include <exception>
#include <iostream>
#include <mutex>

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
