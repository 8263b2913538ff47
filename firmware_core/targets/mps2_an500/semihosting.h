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

// Host files (QEMU's semihosting with target=native reads and writes the host's files).
// open: mode "rb" or "wb"; returns a handle >= 0, or -1. read/write: returns the number of
// bytes NOT transferred (0 = all), as SYS_READ / SYS_WRITE do. close: 0 on success.
int semihost_open(const char* path, const char* mode);
int semihost_read(int handle, void* buffer, unsigned bytes);
int semihost_write_file(int handle, const void* buffer, unsigned bytes);
int semihost_close(int handle);
// The command line QEMU passes (-semihosting-config ...,arg=A,arg=B: "A B"), NUL-terminated
// into `buffer`; false if there is none or it does not fit.
bool semihost_command_line(char* buffer, unsigned capacity);
// The command line split at spaces into argv (pointers into `buffer`, which the words are
// written to); returns argc (0 without a command line), at most max_args.
int semihost_args(char* buffer, unsigned capacity, char** argv, int max_args);

}  // namespace board
}  // namespace sf
