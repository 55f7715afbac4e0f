#include "analysis/core/interruption.h"

#include <csignal>

namespace ledvae {

namespace {

volatile std::sig_atomic_t pending = 0;

extern "C" void record_signal(int signal) {
  if (pending == signal) {  // the second one: the user means it
    std::signal(signal, SIG_DFL);
    std::raise(signal);
    return;
  }
  pending = signal;
}

}  // namespace

void install_interrupt_handlers() {
  std::signal(SIGINT, record_signal);
  std::signal(SIGTERM, record_signal);
}

std::string signal_name(int signal) {
  if (signal == SIGINT) return "SIGINT";
  if (signal == SIGTERM) return "SIGTERM";
  return "signal " + std::to_string(signal);
}

void throw_if_interrupted(const std::string& where) {
  const int signal = pending;
  if (signal == 0) return;
  throw Interrupted(signal, "interrupted by " + signal_name(signal) + (where.empty() ? "" : " " + where));
}

}  // namespace ledvae
