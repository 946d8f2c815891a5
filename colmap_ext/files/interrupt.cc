#include "colmap_ext/files/interrupt.h"

#include <csignal>

namespace colmap_ext {
namespace {

volatile std::sig_atomic_t g_interrupted = 0;
using Handler = void (*)(int);
Handler g_previous_int = SIG_DFL;
Handler g_previous_term = SIG_DFL;

// The first signal asks for a clean stop; a second one ends the process at
// once (what is committed stays committed).
void OnSignal(const int signal) {
  g_interrupted = 1;
  std::signal(signal, SIG_DFL);
}

}  // namespace

ScopedInterruptHandler::ScopedInterruptHandler() {
  g_interrupted = 0;
  g_previous_int = std::signal(SIGINT, OnSignal);
  g_previous_term = std::signal(SIGTERM, OnSignal);
}

ScopedInterruptHandler::~ScopedInterruptHandler() {
  std::signal(SIGINT, g_previous_int);
  std::signal(SIGTERM, g_previous_term);
}

bool ScopedInterruptHandler::Interrupted() { return g_interrupted != 0; }

}  // namespace colmap_ext
