// ARM semihosting calls (bkpt 0xAB) for the emulated board: text output and the exit status
// that QEMU returns to its caller. Used instead of newlib's rdimon so that no stdio (and no
// stdio malloc) is linked into the image.
#pragma once

namespace sf {
namespace board {

// Writes a NUL-terminated string to the host's console (SYS_WRITE0).
void semihost_write(const char* text);
// Ends the emulation; `status` becomes qemu-system-arm's exit status (SYS_EXIT_EXTENDED).
[[noreturn]] void semihost_exit(int status);

}  // namespace board
}  // namespace sf
