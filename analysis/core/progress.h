// ProgressBar for long loops, on stderr: a bar with rate and ETA on a terminal, a plain line every
// ~10 % (and at most every 2 s) otherwise; silent for loops that finish in under a second.
// advance() may be called from several threads.
#pragma once
#include <chrono>
#include <mutex>
#include <string>

namespace ledvae {

class ProgressBar {
 public:
  // total < 0: not known in advance (a count and a rate are shown instead of a bar and an ETA).
  ProgressBar(std::string label, long long total);
  ~ProgressBar();
  void advance(long long steps = 1);
  void finish();

 private:
  void draw(bool final);
  std::string label_;
  long long total_, done_ = 0;
  std::chrono::steady_clock::time_point start_, last_draw_;
  bool terminal_, drawn_ = false, finished_ = false;
  int last_decile_ = 0;
  std::mutex mutex_;
};

// Global switch (ledvae --quiet) for progress output.
void set_progress_enabled(bool enabled);
bool progress_enabled();

// What a long-running workflow or study tells its user while it works: numbered steps and notes on
// stdout ("[3/9] prepare"), loop bars on stderr. The CLI passes one that prints; the demo one that
// indents; tests and embedders a silent one.
class Progress {
 public:
  explicit Progress(bool print = true, std::string indent = "") : print_(print), indent_(std::move(indent)) {}
  void step(const std::string& text) const;  // one line
  bool printing() const { return print_ && progress_enabled(); }
  const std::string& indent() const { return indent_; }

 private:
  bool print_;
  std::string indent_;
};

}  // namespace ledvae
