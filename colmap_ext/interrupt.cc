#include "colmap_ext/interrupt.h"

#include <csignal>

namespace colmap_ext {
namespace {

volatile std::sig_atomic_t g_interrupted = 0;
using Handler = void (*)(int);
Handler g_previous_int = SIG_DFL;
Handler g_previous_term = SIG_DFL;

void OnSignal(int) { g_interrupted = 1; }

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
