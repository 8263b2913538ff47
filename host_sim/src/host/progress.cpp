#include "slowfeat/host/progress.h"

#include <unistd.h>

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace sf {
namespace host {

ProgressLine::ProgressLine(std::FILE* out, double plain_interval_s)
    : out_(out), terminal_(::isatty(::fileno(out)) != 0), interval_(plain_interval_s) {
  if (const char* env = std::getenv("SLOWFEAT_PROGRESS_INTERVAL")) {
    const double v = std::strtod(env, nullptr);
    if (v >= 0) interval_ = v;
  }
}

void ProgressLine::clear_block() {
  if (block_lines_ > 1) std::fprintf(out_, "\033[%dF", block_lines_ - 1);
  if (block_lines_ > 0 || open_) std::fprintf(out_, "\r\033[J");
  block_lines_ = 0;
  open_ = false;
}

void ProgressLine::update_block(const std::string& text, bool force) {
  if (!terminal_) {
    update(text, force);
    return;
  }
  clear_block();
  std::fputs(text.c_str(), out_);
  std::fflush(out_);
  block_lines_ = 1;
  for (char c : text) block_lines_ += c == '\n';
  open_ = true;
}

ProgressLine::~ProgressLine() { finish(); }

void ProgressLine::update(const std::string& text, bool force) {
  const auto now = std::chrono::steady_clock::now();
  if (terminal_) {
    clear_block();
    std::fprintf(out_, "%s", text.c_str());
    std::fflush(out_);
    open_ = true;
    block_lines_ = 1;
    return;
  }
  if (!force && printed_ && std::chrono::duration<double>(now - last_).count() < interval_) return;
  std::fprintf(out_, "%s\n", text.c_str());
  std::fflush(out_);
  last_ = now;
  printed_ = true;
}

void ProgressLine::message(const std::string& text) {
  if (terminal_) clear_block();
  std::fprintf(out_, "%s\n", text.c_str());
  std::fflush(out_);
}

void ProgressLine::finish() {
  if (open_) {
    std::fprintf(out_, "\n");
    std::fflush(out_);
  }
  open_ = false;
  block_lines_ = 0;
}

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long s = std::lround(seconds);
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof(buf), "%ldh%02ldm", s / 3600, (s / 60) % 60);
  else if (s >= 60)
    std::snprintf(buf, sizeof(buf), "%ldm%02lds", s / 60, s % 60);
  else
    std::snprintf(buf, sizeof(buf), "%lds", s);
  return buf;
}

double parse_duration(const std::string& text) {
  // Pairs of <digits><unit> in format_duration's order: h, m, s; at least one.
  double total = 0.0;
  size_t i = 0;
  int pairs = 0;
  const char* units = "hms";
  while (i < text.size() && std::isdigit(static_cast<unsigned char>(text[i]))) {
    long v = 0;
    for (; i < text.size() && std::isdigit(static_cast<unsigned char>(text[i])); ++i) v = v * 10 + (text[i] - '0');
    const char* u = i < text.size() ? std::strchr(units, text[i]) : nullptr;
    if (!u || *u == '\0') return -1.0;
    total += static_cast<double>(v) * (*u == 'h' ? 3600 : *u == 'm' ? 60 : 1);
    units = u + 1;  // the next unit is a smaller one
    ++i;
    ++pairs;
  }
  return pairs ? total : -1.0;
}

double progress_line_eta_s(const std::string& line) {
  const size_t at = line.rfind("ETA ");
  return at == std::string::npos ? -1.0 : parse_duration(line.substr(at + 4));
}

}  // namespace host
}  // namespace sf
