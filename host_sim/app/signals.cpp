#include "signals.h"

#include <unistd.h>

#include <csignal>

namespace sf {
namespace app {
namespace {

std::atomic<int> g_stop{0};

extern "C" void on_stop_signal(int sig) {
  if (g_stop.load() != 0) _exit(128 + sig);  // second signal: the user means it
  g_stop.store(sig);
  static const char msg[] = "\nslowfeat: stopping after the current episode (again to quit at once)\n";
  (void)!::write(2, msg, sizeof(msg) - 1);
}

}  // namespace

const std::atomic<int>& install_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  return g_stop;
}

int stop_signal_exit_code() { return g_stop.load() ? 128 + g_stop.load() : 1; }

}  // namespace app
}  // namespace sf
