// Counts this thread's C++ allocations (operator new), so that a test can
// check that a loop makes none. Off under AddressSanitizer, which needs its
// own operator new.
#pragma once

namespace chor::test {

bool allocations_counted();   // false where the counter is compiled out
void count_allocations(bool on);  // on: reset the count and start counting
long allocations();

}  // namespace chor::test
