// How a long computation is stopped early, shared by the algorithm libraries
// (retrieval/, parallel_sfm/): the caller passes a StopCallback that is polled
// between units of work, and a stopped computation throws Stopped, returning
// nothing. The commands turn Ctrl-C into the callback (colmap_ext/files/interrupt.h)
// and Stopped into exit code 130.
#pragma once

#include <functional>
#include <stdexcept>

namespace colmap_ext {

// Returns true when the computation should end; may be empty (never stop).
using StopCallback = std::function<bool()>;

// Thrown when a StopCallback ended a computation early.
struct Stopped : std::runtime_error {
  Stopped() : std::runtime_error("stopped") {}
};

// Throws Stopped if `stop` is set and returns true.
inline void ThrowIfStopped(const StopCallback& stop) {
  if (stop && stop()) throw Stopped();
}

}  // namespace colmap_ext
