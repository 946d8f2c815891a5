// What both commands do around their work: option-check reporting, the
// exit status of an interrupted run, and turning errors into messages.
#pragma once

#include <functional>
#include <string>
#include <utility>

#include "colmap_ext/options/option_registry.h"
#include "util/option_manager.h"

namespace colmap_ext {

// Exit status of a run stopped by Ctrl-C or SIGTERM (128 + SIGINT).
constexpr int kExitInterrupted = 130;

// False, after printing which option section was invalid, when !valid.
bool ReportOptionCheck(bool valid, const std::string& section,
                       const std::string& command);

// For a rule between options (CHECK_OPTION would print the C++ expression):
// false, after "ERROR: <message>", when !holds.
[[nodiscard]] bool OptionRule(bool holds, const std::string& message);

// While alive, an exit of the process through exit() -- COLMAP's SQLite
// wrapper exits on any SQLite error, e.g. a lock held longer than the busy
// timeout or a full disk -- prints "ERROR: <note>" after COLMAP's message.
class ScopedExitNote {
 public:
  explicit ScopedExitNote(std::string note);
  ~ScopedExitNote();
  ScopedExitNote(const ScopedExitNote&) = delete;
  ScopedExitNote& operator=(const ScopedExitNote&) = delete;
};

// COLMAP's options (OptionManager::Write), then ours (`ours`), which it does
// not know, into the ini file at `path`; with `header` (a comment line,
// beginning with '#') first. Throws when it cannot be written.
void WriteProjectIni(const colmap::OptionManager& manager,
                     const OptionRegistry& ours, const std::string& path,
                     const std::string& header = "");

// Runs `body`; an exception it throws is printed as "ERROR: <what>" and gives
// EXIT_FAILURE.
int RunReportingErrors(const std::function<int()>& body);

}  // namespace colmap_ext
