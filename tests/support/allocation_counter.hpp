// A count of every global operator new of this test binary (the replacements
// are in allocation_counter.cpp), for asserting that a stretch of code
// allocates nothing.
#pragma once

#include <cstddef>

namespace swingspin::control_test {

/// Allocations through any global operator new (plain, array, aligned,
/// nothrow) since the program started.
std::size_t allocation_count() noexcept;

}  // namespace swingspin::control_test
