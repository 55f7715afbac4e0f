// Progress for long loops, on stderr: a bar with rate and ETA on a terminal, a plain line every
// ~10 % (and at most every 2 s) otherwise; silent for loops that finish in under a second.
// advance() may be called from several threads.
#pragma once
#include <chrono>
#include <mutex>
#include <string>

namespace ledvae {

class Progress {
 public:
  Progress(std::string label, long long total);
  ~Progress();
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

}  // namespace ledvae
