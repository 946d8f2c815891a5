// Ctrl-C (SIGINT) and SIGTERM turn into a flag that long stages poll, so a
// command can stop cleanly at the next safe point (after the current block of
// matches, before any output is written). A second Ctrl-C ends the process
// at once, as the default handler would.
#pragma once

namespace colmap_ext {

// Installs the handlers for its lifetime and restores the previous ones.
class ScopedInterruptHandler {
 public:
  ScopedInterruptHandler();
  ~ScopedInterruptHandler();
  ScopedInterruptHandler(const ScopedInterruptHandler&) = delete;
  ScopedInterruptHandler& operator=(const ScopedInterruptHandler&) = delete;

  // True once SIGINT or SIGTERM has arrived.
  static bool Interrupted();
};

}  // namespace colmap_ext
