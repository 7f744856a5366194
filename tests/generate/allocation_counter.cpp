// The replaceable operator new counts; it lives in its own file so that no
// caller sees both it and the standard delete inlined together.
#include "generate/allocation_counter.hpp"

#include <cstdlib>
#include <new>

namespace {
thread_local bool counting = false;
thread_local long counted = 0;
}  // namespace

#if !defined(__SANITIZE_ADDRESS__)
void* operator new(std::size_t size) {
  if (counting) ++counted;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#endif

namespace chor::test {

bool allocations_counted() {
#if defined(__SANITIZE_ADDRESS__)
  return false;
#else
  return true;
#endif
}

void count_allocations(bool on) {
  if (on) counted = 0;
  counting = on;
}

long allocations() { return counted; }

}  // namespace chor::test
