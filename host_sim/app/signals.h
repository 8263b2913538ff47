// SIGINT / SIGTERM for long commands: the first one sets a flag the work loop polls (it
// finishes its unit of work, saves, and returns); a second one exits at once.
#pragma once

#include <atomic>

namespace sf {
namespace app {

// Installs the handlers (once) and returns the flag: 0, or the signal number received.
const std::atomic<int>& install_stop_signals();
// 128 + the received signal (130 for SIGINT, 143 for SIGTERM); 1 if none was received.
int stop_signal_exit_code();

}  // namespace app
}  // namespace sf
