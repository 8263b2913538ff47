#include "semihosting.h"

#include <cstdint>

namespace sf {
namespace board {

namespace {

constexpr int kSysOpen = 0x01;
constexpr int kSysClose = 0x02;
constexpr int kSysWrite = 0x05;
constexpr int kSysRead = 0x06;
constexpr int kSysWrite0 = 0x04;
constexpr int kSysGetCmdline = 0x15;
constexpr int kSysExitExtended = 0x20;
constexpr uint32_t kAdpStoppedApplicationExit = 0x20026;

int semihost_call(int op, const void* arg) {
  register int r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

}  // namespace

void semihost_write(const char* text) { (void)semihost_call(kSysWrite0, text); }

int semihost_open(const char* path, const char* mode) {
  unsigned length = 0;
  while (path[length]) ++length;
  // ISO C fopen modes map to SYS_OPEN mode numbers: "rb" = 1, "wb" = 5.
  const uint32_t m = (mode[0] == 'w') ? 5u : 1u;
  const uint32_t block[3] = {reinterpret_cast<uint32_t>(path), m, length};
  return semihost_call(kSysOpen, block);
}

int semihost_read(int handle, void* buffer, unsigned bytes) {
  const uint32_t block[3] = {static_cast<uint32_t>(handle), reinterpret_cast<uint32_t>(buffer), bytes};
  return semihost_call(kSysRead, block);
}

int semihost_write_file(int handle, const void* buffer, unsigned bytes) {
  const uint32_t block[3] = {static_cast<uint32_t>(handle), reinterpret_cast<uint32_t>(buffer), bytes};
  return semihost_call(kSysWrite, block);
}

int semihost_close(int handle) {
  const uint32_t block[1] = {static_cast<uint32_t>(handle)};
  return semihost_call(kSysClose, block);
}

bool semihost_command_line(char* buffer, unsigned capacity) {
  uint32_t block[2] = {reinterpret_cast<uint32_t>(buffer), capacity};
  if (capacity == 0 || semihost_call(kSysGetCmdline, block) != 0) return false;
  buffer[block[1] < capacity ? block[1] : capacity - 1] = '\0';
  return true;
}

void semihost_exit(int status) {
  // The parameter block {reason, subcode}: QEMU exits with `subcode` for an application exit.
  const uint32_t block[2] = {kAdpStoppedApplicationExit, static_cast<uint32_t>(status)};
  (void)semihost_call(kSysExitExtended, block);
  for (;;) {
  }
}

int semihost_args(char* buffer, unsigned capacity, char** argv, int max_args) {
  int argc = 0;
  if (!semihost_command_line(buffer, capacity)) return 0;
  for (char* p = buffer; *p && argc < max_args;) {
    while (*p == ' ') *p++ = '\0';
    if (!*p) break;
    argv[argc++] = p;
    while (*p && *p != ' ') ++p;
  }
  return argc;
}

}  // namespace board
}  // namespace sf
