#pragma once
// Progress of long work on stderr: nothing for the first 2 s (ENDOCAST_PROGRESS_AFTER_S changes
// that, for tests), then a bar redrawn in place on a terminal, or a plain line per 10 % when
// stderr is a pipe or a file; flushed as it goes.

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <unistd.h>

namespace endocast::cli {

class ProgressLine {
public:
  explicit ProgressLine(std::string what) : what_(std::move(what)), start_(std::chrono::steady_clock::now()),
                                            terminal_(::isatty(STDERR_FILENO) != 0) {
    if (const char* after = std::getenv("ENDOCAST_PROGRESS_AFTER_S")) quiet_s_ = std::atof(after);
  }
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;
  ~ProgressLine() { finish(); }

  /// The fraction done, 0 to 1.
  void operator()(double fraction) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    if (s < quiet_s_ && (fraction < 1.0 || !shown_)) return;
    const int percent = fraction <= 0 ? 0 : fraction >= 1 ? 100 : int(fraction * 100);
    if (terminal_) {
      if (percent == last_) return;
      constexpr int width = 30;
      const int filled = percent * width / 100;
      std::fprintf(stderr, "\r%s [%s%s] %3d %% %5.1f s", what_.c_str(), std::string(std::size_t(filled), '#').c_str(),
                   std::string(std::size_t(width - filled), ' ').c_str(), percent, s);
    } else {
      if (percent / 10 == last_ / 10 && last_ >= 0) return;
      std::fprintf(stderr, "%s: %d %% after %.1f s\n", what_.c_str(), percent / 10 * 10, s);
    }
    std::fflush(stderr);
    shown_ = true;
    last_ = percent;
  }

  /// Ends the bar's line (only if one was shown).
  void finish() {
    if (shown_ && terminal_) std::fputc('\n', stderr);
    shown_ = false;
  }

private:
  std::string what_;
  std::chrono::steady_clock::time_point start_;
  bool terminal_ = false, shown_ = false;
  int last_ = -1;
  double quiet_s_ = 2.0;
};

}  // namespace endocast::cli
