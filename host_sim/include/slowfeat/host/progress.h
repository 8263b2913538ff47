// Progress output of long runs: on a terminal one line (or block of lines) refreshed in
// place; otherwise (a log file, CI, a pipe) plain lines at most every `plain_interval`
// seconds, so logs stay short. SLOWFEAT_PROGRESS_INTERVAL (seconds) overrides the interval
// (the job runner sets it, to read its jobs' progress from their logs).
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace sf {
namespace host {

class ProgressLine {
 public:
  explicit ProgressLine(std::FILE* out = stdout, double plain_interval_s = 30.0);
  ~ProgressLine();
  // Shows `text` (refreshes on a terminal; printed when the interval passed, or `force`).
  void update(const std::string& text, bool force = false);
  // The same for several lines ("\n"-separated) refreshed together.
  void update_block(const std::string& text, bool force = false);
  // A normal line of output that must not be overwritten by the next update.
  void message(const std::string& text);
  // Ends the refreshed line (a newline on a terminal).
  void finish();
  bool is_terminal() const { return terminal_; }

 private:
  std::FILE* out_;
  bool terminal_;
  void clear_block();
  bool open_ = false;  // a refreshed line is on screen
  int block_lines_ = 0;  // lines of the refreshed block on screen (terminal)
  double interval_;
  std::chrono::steady_clock::time_point last_{};
  bool printed_ = false;
};

// "1h02m", "4m05s", "12s".
std::string format_duration(double seconds);

// The seconds of a format_duration text ("1h02m" -> 3720), read from the start of `text`;
// negative when it does not start with one ("?", "", "3 m").
double parse_duration(const std::string& text);

// The seconds a progress line's last "ETA <duration>" gives; negative when it has none (or
// "ETA ?"). The job runner reads its jobs' own estimates from their logs with it.
double progress_line_eta_s(const std::string& line);

}  // namespace host
}  // namespace sf
