// A polite stop on SIGINT (Ctrl-C) and SIGTERM (a job scheduler's): the handler only records the signal;
// long loops call throw_if_interrupted() at points where stopping leaves nothing half-done, the
// Interrupted error unwinds (staged outputs are removed, a trainer saves its checkpoint first) and the
// CLI exits with 128 + the signal. A second signal of the same kind ends the process at once.
#pragma once
#include <stdexcept>
#include <string>

namespace ledvae {

class Interrupted : public std::runtime_error {
 public:
  Interrupted(int signal, const std::string& what) : std::runtime_error(what), signal_(signal) {}
  int signal() const { return signal_; }

 private:
  int signal_;
};

// Installs the handlers for SIGINT and SIGTERM (the CLI does; a library caller may).
void install_interrupt_handlers();
// "SIGINT", "SIGTERM", or "signal N".
std::string signal_name(int signal);
// Throws Interrupted ("interrupted by SIGTERM" + where) when a signal is pending. Main thread only.
void throw_if_interrupted(const std::string& where = "");

}  // namespace ledvae
