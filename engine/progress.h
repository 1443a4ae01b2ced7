#pragma once
// The progress line of the long commands (`socnav eval`, `socnav train`), one printer for both:
// on a terminal the line is rewritten in place, otherwise a plain line is printed every
// `plain_interval_s`. Notes (a validation result, a resume) go on lines of their own without
// tearing the progress line.
#include <chrono>
#include <cstdint>
#include <string>

namespace socnav {

class ProgressLine {
 public:
  ProgressLine(bool enabled, double tty_interval_s, double plain_interval_s = 10.0);
  ~ProgressLine() { End(); }
  bool enabled() const { return enabled_; }
  // Whether a line is due now (always false when disabled).
  bool Due() const;
  // Prints `text` as the progress line (prefixed, e.g. "eval: ") and restarts the interval.
  void Print(const std::string& text);
  // A line of its own on stderr.
  void Note(const std::string& text);
  // Ends a line left open on a terminal.
  void End();

 private:
  bool enabled_, tty_;
  double interval_s_;
  std::chrono::steady_clock::time_point last_;
  bool dirty_ = false;
};

// 1:02:03; 1.23M / 45.6k / 789; 1h02m / 3m04s ("?" for an unknown or negative time).
std::string FormatClock(double seconds);
std::string FormatCount(double v);
std::string FormatDuration(double seconds);

}  // namespace socnav
