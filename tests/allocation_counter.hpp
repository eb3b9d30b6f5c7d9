// Counts every heap allocation of the test binary that links allocation_counter.cpp, to show
// that code under test does not allocate.
#pragma once

namespace galvaplan::testing {
long AllocationCount();
}  // namespace galvaplan::testing
