// Instruction-count marks for tools/qemu_icount (the QEMU plugin): sf_icount_mark(label)
// ends a measured region and names it; the plugin writes the instructions executed between
// the previous mark and this one, without the marking itself. With marks disabled (the
// default) a mark costs a call and a test, and prints nothing.
#pragma once

namespace sf {
namespace board {

void icount_enable(bool on);
bool icount_enabled();

}  // namespace board
}  // namespace sf

extern "C" {
// Both are the plugin's hooks (their addresses are passed to it): keep them out of line.
void sf_icount_mark(const char* label);
void sf_icount_resume(void);
}
