#pragma once
/// \file
/// The training progress display on a stream (standard error by default): epoch, step, loss, learning rate,
/// samples per second and the estimated time left. On a terminal one line is redrawn in place with '\r';
/// otherwise (a log file, CI) a plain line is printed at most every `interval_seconds`, so logs stay short.
/// Single-threaded.

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <ostream>
#include <sstream>
#include <string>

#include <unistd.h>

namespace dyngraph::train {

enum class ProgressMode {
  automatic,  ///< redrawn bar when the stream is std::cerr and standard error is a terminal, else lines
  bar,        ///< always redraw with '\r'
  lines,      ///< plain periodic lines
  off,        ///< nothing
};

/// What one progress update shows.
struct ProgressStatus {
  std::int64_t epoch = 0, epochs = 0;          ///< 1-based epoch; epochs 0: unbounded
  std::int64_t step = 0, planned_steps = 0;    ///< planned 0: unknown
  double loss = 0, learning_rate = 0, samples_per_second = 0;
  double eta_seconds = -1;                     ///< < 0: unknown
};

/// "1h02m", "3m05s", "12s".
inline std::string format_duration(double seconds) {
  if (!(seconds >= 0)) return "?";
  const auto s = static_cast<long long>(seconds + 0.5);
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%lldh%02lldm", s / 3600, (s / 60) % 60);
  else if (s >= 60)
    std::snprintf(buf, sizeof buf, "%lldm%02llds", s / 60, s % 60);
  else
    std::snprintf(buf, sizeof buf, "%llds", s);
  return buf;
}

class ProgressBar {
public:
  explicit ProgressBar(std::ostream& os = std::cerr, ProgressMode mode = ProgressMode::automatic,
                       double interval_seconds = 10)
      : os_(os), interval_(interval_seconds) {
    if (mode == ProgressMode::automatic)
      mode = (&os == &std::cerr && ::isatty(STDERR_FILENO) == 1) ? ProgressMode::bar : ProgressMode::lines;
    mode_ = mode;
  }
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;
  ~ProgressBar() { finish(); }

  /// Shows `s`: redraws the bar, or prints a line if the interval has passed since the last one (or `force`).
  void update(const ProgressStatus& s, bool force = false) {
    if (mode_ == ProgressMode::off) return;
    const auto now = std::chrono::steady_clock::now();
    if (mode_ == ProgressMode::lines && !force && printed_any_ &&
        std::chrono::duration<double>(now - last_print_).count() < interval_)
      return;
    last_print_ = now;
    printed_any_ = true;
    std::ostringstream line;
    line << "epoch " << s.epoch;
    if (s.epochs > 0) line << "/" << s.epochs;
    line << "  step " << s.step;
    if (s.planned_steps > 0) line << "/" << s.planned_steps;
    line << "  loss " << std::setprecision(4) << s.loss << "  lr " << std::setprecision(3) << s.learning_rate << "  "
         << std::fixed << std::setprecision(1) << s.samples_per_second << " samples/s  ETA "
         << format_duration(s.eta_seconds);
    if (mode_ == ProgressMode::bar) {
      std::string text = line.str();
      const std::size_t width = text.size();
      if (width < last_width_) text.append(last_width_ - width, ' ');
      last_width_ = width;
      os_ << '\r' << text << std::flush;
      on_line_ = true;
    } else {
      os_ << line.str() << '\n' << std::flush;
    }
  }

  /// Prints a message on its own line (ending the bar's line first).
  void message(const std::string& text) {
    if (mode_ == ProgressMode::off) return;
    finish();
    os_ << text << '\n' << std::flush;
  }

  /// Ends the bar's line (no-op in line mode).
  void finish() {
    if (on_line_) os_ << '\n' << std::flush;
    on_line_ = false;
    last_width_ = 0;
  }

private:
  std::ostream& os_;
  ProgressMode mode_ = ProgressMode::lines;
  double interval_;
  bool printed_any_ = false, on_line_ = false;
  std::size_t last_width_ = 0;
  std::chrono::steady_clock::time_point last_print_{};
};

}  // namespace dyngraph::train
