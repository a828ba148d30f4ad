#pragma once
// Allocations made inside a real-time section (alloc_counter.cpp replaces operator new).
#include <atomic>
#include <cstdint>

namespace ahrs::test {
std::uint64_t realtime_allocations();
}  // namespace ahrs::test
