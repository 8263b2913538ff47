#include "icount.h"

#include "semihosting.h"

namespace {
bool g_enabled = false;
}

namespace sf {
namespace board {

void icount_enable(bool on) { g_enabled = on; }
bool icount_enabled() { return g_enabled; }

}  // namespace board
}  // namespace sf

extern "C" {

__attribute__((noinline, used)) void sf_icount_resume(void) { __asm__ volatile("" ::: "memory"); }

__attribute__((noinline, used)) void sf_icount_mark(const char* label) {
  // The plugin snapshots here (entry) and at sf_icount_resume: the printing between the two
  // is not counted in any region.
  if (!g_enabled) return;
  sf::board::semihost_write("@@mark ");
  sf::board::semihost_write(label);
  sf::board::semihost_write("\n");
  sf_icount_resume();
}

}  // extern "C"
