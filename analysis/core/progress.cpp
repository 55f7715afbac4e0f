#include "analysis/core/progress.h"

#include <unistd.h>

#include <cstdio>

namespace ledvae {
namespace {
bool g_enabled = true;
}

void set_progress_enabled(bool enabled) { g_enabled = enabled; }
bool progress_enabled() { return g_enabled; }

void Progress::step(const std::string& text) const {
  if (!print_) return;
  std::printf("%s%s\n", indent_.c_str(), text.c_str());
  std::fflush(stdout);
}

ProgressBar::ProgressBar(std::string label, long long total)
    : label_(std::move(label)), total_(total), start_(std::chrono::steady_clock::now()), last_draw_(start_),
      terminal_(::isatty(STDERR_FILENO) != 0) {}

ProgressBar::~ProgressBar() { finish(); }

void ProgressBar::advance(long long steps) {
  std::lock_guard<std::mutex> lock(mutex_);
  done_ += steps;
  if (!g_enabled || total_ == 0) return;
  const auto now = std::chrono::steady_clock::now();
  const double since_start = std::chrono::duration<double>(now - start_).count();
  const double since_draw = std::chrono::duration<double>(now - last_draw_).count();
  if (since_start < 1.0) return;
  if (total_ < 0) {  // unknown total: a count and a rate now and then
    if (since_draw >= (terminal_ ? 0.2 : 5.0)) draw(false);
    return;
  }
  if (terminal_) {
    if (since_draw >= 0.2 || done_ == total_) draw(false);
  } else {
    const int decile = static_cast<int>(10 * done_ / total_);
    if (decile > last_decile_ && since_draw >= 2.0) {
      last_decile_ = decile;
      draw(false);
    }
  }
}

void ProgressBar::draw(bool final) {
  last_draw_ = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(last_draw_ - start_).count();
  const double rate = elapsed > 0 ? done_ / elapsed : 0;
  const double eta = rate > 0 ? (total_ - done_) / rate : 0;
  const double fraction = total_ > 0 ? static_cast<double>(done_) / total_ : 1.0;
  if (total_ < 0) {
    std::fprintf(stderr, terminal_ ? "\r%s: %lld  %.1f/s  %s %.0fs   " : "%s: %lld, %.1f/s, %s %.0fs\n", label_.c_str(), done_, rate,
                 final ? "took" : "elapsed", elapsed);
    if (final && terminal_) std::fputc('\n', stderr);
    std::fflush(stderr);
    drawn_ = true;
    return;
  }
  if (terminal_) {
    char bar[31];
    const int filled = static_cast<int>(30 * fraction);
    for (int i = 0; i < 30; ++i) bar[i] = i < filled ? '#' : '.';
    bar[30] = '\0';
    std::fprintf(stderr, "\r%s [%s] %lld/%lld  %.1f/s  %s %.0fs   ", label_.c_str(), bar, done_, total_, rate,
                 final ? "took" : "ETA", final ? elapsed : eta);
    if (final) std::fputc('\n', stderr);
  } else {
    std::fprintf(stderr, "%s: %lld/%lld (%.0f%%), %.1fs elapsed%s\n", label_.c_str(), done_, total_, 100 * fraction,
                 elapsed, final ? "" : (", ETA " + std::to_string(static_cast<long long>(eta)) + "s").c_str());
  }
  std::fflush(stderr);
  drawn_ = true;
}

void ProgressBar::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  if (g_enabled && drawn_) draw(true);
}

}  // namespace ledvae
