#pragma once
// The progress of `palpate scan` on standard error: a bar on a terminal, otherwise a plain line
// every few seconds, with the rate, the time left and the last stiffness (or readings).

#include <chrono>
#include <ostream>

#include "palp/mapping/scan/session/session_core.hpp"

namespace palp::cli {

// A progress bar on a terminal; otherwise a plain line every few seconds.
class ProgressReporter {
 public:
  ProgressReporter(std::ostream& err, bool terminal) : err_(err), terminal_(terminal) {}

  // Says a hold and its end at once; otherwise draws the bar (at most every 0.1 s) or prints a
  // line (at most every 5 s), and always the last point or line.
  void update(const scan::ScanProgress& p);
  // Ends the bar's line on a terminal.
  void finish();

 private:
  std::ostream& err_;
  bool terminal_;
  bool started_ = false;
  bool dirty_ = false;
  bool paused_ = false;
  int first_done_ = 0;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_print_;
};

}  // namespace palp::cli
