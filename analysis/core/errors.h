// Typed errors that travel up to the CLI, which maps them to exit codes:
// InputError (bad input data) -> 3, UsageError (bad command line) -> 2, DivergedError (a numerical
// failure, e.g. training whose loss became NaN) -> 4, anything else -> 1.
#pragma once
#include <stdexcept>
#include <string>

namespace ledvae {

// The data given to us is wrong: a file that cannot be parsed, a mesh that does not match the
// template, a missing column. The message names the file (and line, vertex or face) and the problem.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The command line asks for something that cannot be done (unknown option value, missing option).
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A computation became non-finite (training diverged). The message says where, what was kept and what to try.
class DivergedError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace ledvae
