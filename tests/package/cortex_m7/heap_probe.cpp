// Allocates once: with slowfeat::heap_trap linked the allocation must never return.
#include <cstdlib>

#include "semihosting.h"

int main() {
  volatile size_t bytes = 32;
  void* p = std::malloc(bytes);
  sf::board::semihost_write(p ? "heap_probe: malloc returned memory\n" : "heap_probe: malloc returned null\n");
  return 0;
}
