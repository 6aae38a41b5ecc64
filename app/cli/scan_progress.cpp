#include "scan_progress.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include <fmt/format.h>

namespace palp::cli {
namespace {

std::string format_duration(double seconds) {
  if (!(seconds >= 0.0) || seconds > 1e7) return "--:--";
  const long s = std::lround(seconds);
  if (s >= 3600) return fmt::format("{}:{:02}:{:02}", s / 3600, (s / 60) % 60, s % 60);
  return fmt::format("{}:{:02}", s / 60, s % 60);
}

}  // namespace

void ProgressReporter::update(const scan::ScanProgress& p) {
  if (p.paused != paused_) {
    // A hold and its end are said at once, whatever the pace of the other lines.
    paused_ = p.paused;
    finish();
    err_ << (p.paused ? "palpate: paused (feed hold): cycle start on the controller continues the scan\n"
                      : "palpate: resumed\n")
         << std::flush;
    return;
  }
  const auto now = std::chrono::steady_clock::now();
  if (!started_) {
    started_ = true;
    start_ = now;
    first_done_ = p.done_at_start;
    last_print_ = now - std::chrono::hours(1);
  }
  const double wall_s = std::chrono::duration<double>(now - start_).count();
  const int probed = p.done - first_done_;
  const double rate = wall_s > 0.0 ? probed / wall_s : 0.0;
  const double eta = rate > 0.0 ? (p.planned - p.done) / rate : -1.0;
  const std::string last = p.counts_lines ? fmt::format("{} readings", p.readings)
                           : std::isnan(p.last_stiffness_n_per_mm)
                               ? std::string("flagged")
                               : fmt::format("{:.3f} N/mm", p.last_stiffness_n_per_mm);
  const char* unit = p.counts_lines ? "line" : "point";
  if (terminal_) {
    if (now - last_print_ < std::chrono::milliseconds(100) && p.done != p.planned) return;
    const int width = 30;
    const int filled = p.planned > 0 ? std::min(width, width * p.done / p.planned) : 0;
    err_ << fmt::format("\r[{}{}] {}/{} {:.1f} {}s/s ETA {} last {}   ", std::string(filled, '#'),
                        std::string(width - filled, '.'), p.done, p.planned, rate, unit, format_duration(eta),
                        last)
         << std::flush;
    dirty_ = true;
  } else {
    if (now - last_print_ < std::chrono::seconds(5) && p.done != p.planned) return;
    err_ << fmt::format("palpate: {}/{} {}{}, {:.1f} {}s/s, ETA {}, last {}, physical time {}\n", p.done,
                        p.planned, unit, p.planned == 1 ? "" : "s", rate, unit, format_duration(eta), last,
                        format_duration(p.physical_elapsed_s));
  }
  last_print_ = now;
}

void ProgressReporter::finish() {
  if (terminal_ && dirty_) err_ << "\n";
  dirty_ = false;
}

}  // namespace palp::cli
