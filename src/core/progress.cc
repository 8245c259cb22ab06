#include "core/progress.h"

#include <algorithm>

#include <unistd.h>

namespace vdtm {

Progress::Progress(std::string label, int total, bool quiet, int plain_every)
    : label_(std::move(label)),
      total_(std::max(total, 0)),
      quiet_(quiet),
      terminal_(::isatty(STDERR_FILENO) == 1),
      plain_every_(plain_every > 0 ? plain_every : std::max(1, total_ / 10)),
      start_(std::chrono::steady_clock::now()) {}

void Progress::Skip(int count) {
  done_ += count;
  if (!quiet_ && count > 0) {
    std::fprintf(stderr, "%s: %d of %d already done, skipped\n", label_.c_str(), count, total_);
  }
}

void Progress::Step() {
  ++done_;
  ++worked_;
  if (quiet_) return;
  if (terminal_ || worked_ % plain_every_ == 0 || done_ == total_) Print(false);
}

void Progress::Finish() {
  if (quiet_) return;
  Print(true);
}

void Progress::Print(bool final_line) {
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = seconds > 0.0 ? worked_ / seconds : 0.0;
  const int left = total_ - done_;
  const double eta = rate > 0.0 ? left / rate : 0.0;
  const int eta_s = static_cast<int>(eta + 0.5);
  if (terminal_) {
    constexpr int kWidth = 30;
    const int filled = total_ > 0 ? kWidth * done_ / total_ : kWidth;
    std::string bar(static_cast<size_t>(filled), '=');
    if (filled < kWidth) bar += '>';
    bar.resize(kWidth, ' ');
    std::fprintf(stderr, "\r%s [%s] %d/%d  %.2f/s  ETA %02d:%02d ", label_.c_str(), bar.c_str(), done_,
                 total_, rate, eta_s / 60, eta_s % 60);
    if (final_line) std::fprintf(stderr, "\n");
  } else if (!final_line) {
    std::fprintf(stderr, "%s: %d/%d done, %.2f/s, ETA %ds\n", label_.c_str(), done_, total_, rate, eta_s);
  }
  if (final_line) {
    std::fprintf(stderr, "%s: %d/%d done (%d rendered in %.1f s, %.2f/s)\n", label_.c_str(), done_,
                 total_, worked_, seconds, rate);
  }
  std::fflush(stderr);
}

}  // namespace vdtm
