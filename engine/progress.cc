#include "engine/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace socnav {

ProgressLine::ProgressLine(bool enabled, double tty_interval_s, double plain_interval_s)
    : enabled_(enabled),
      tty_(::isatty(::fileno(stderr)) == 1),
      interval_s_(tty_ ? tty_interval_s : plain_interval_s),
      last_(std::chrono::steady_clock::now()) {}

bool ProgressLine::Due() const {
  if (!enabled_) return false;
  const auto now = std::chrono::steady_clock::now();
  return std::chrono::duration<double>(now - last_).count() >= interval_s_;
}

void ProgressLine::Print(const std::string& text) {
  if (!enabled_) return;
  last_ = std::chrono::steady_clock::now();
  std::fprintf(stderr, "%s%s%s", tty_ ? "\r" : "", text.c_str(), tty_ ? "\033[K" : "\n");
  std::fflush(stderr);
  dirty_ = tty_;
}

void ProgressLine::Note(const std::string& text) {
  if (!enabled_) return;
  End();
  std::fprintf(stderr, "%s\n", text.c_str());
  std::fflush(stderr);
}

void ProgressLine::End() {
  if (dirty_) std::fprintf(stderr, "\n");
  dirty_ = false;
}

std::string FormatClock(double seconds) {
  const int64_t s = int64_t(std::max(0.0, seconds));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld", (long long)(s / 3600),
                (long long)(s / 60 % 60), (long long)(s % 60));
  return buf;
}

std::string FormatCount(double v) {
  char buf[32];
  if (v >= 1e6)
    std::snprintf(buf, sizeof buf, "%.2fM", v / 1e6);
  else if (v >= 1e4)
    std::snprintf(buf, sizeof buf, "%.1fk", v / 1e3);
  else
    std::snprintf(buf, sizeof buf, "%.0f", v);
  return buf;
}

std::string FormatDuration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  char buf[32];
  const long t = long(s + 0.5);
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  else
    std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  return buf;
}

}  // namespace socnav
