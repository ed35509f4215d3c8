// A deliberately bad image for mcu.no_heap_elf_catches: it allocates with malloc and with
// operator new (whose failure path throws std::bad_alloc), so the no-heap check of linked
// ELFs (check_elf_no_heap.py) must report it and name what pulled the allocators in.
#include <cstdint>
#include <cstdlib>

#include "hal/cortex_m/semihosting.hpp"
#include "hal/cortex_m/startup.hpp"

namespace {

// Keeps the compiler from eliding an allocation it can see is unused.
void escape(void* p) {
  asm volatile("" : : "r"(p) : "memory");
}

}  // namespace

extern "C" int swarm_image_main() {
  void* p = std::malloc(16);
  escape(p);
  int* q = new int[4];
  escape(q);
  std::free(p);
  delete[] q;
  swarm::hal::cortex_m::semihosting::exit(0);
}
