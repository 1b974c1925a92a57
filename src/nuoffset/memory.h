/// @file memory.h
/// @brief This process's memory: what is available, the default budget, the peak so far, and
/// the refusal of a run whose estimate exceeds its budget.
#pragma once

#include <cstddef>

namespace nuoffset {

/// Memory available to this process now (bytes): /proc/meminfo's MemAvailable, else the
/// physical memory, else 8 GiB.
size_t availableMemoryBytes();

/// The budget (bytes) of a run that names none (@a budget == 0): 90% of the memory
/// available now; @a budget itself otherwise.
size_t memoryBudgetOrDefault(size_t budget);

/// Peak resident memory of this process so far (bytes).
size_t peakRssBytes();

/// Give the heap's free pages back to the system (glibc's malloc_trim; nothing elsewhere).
/// A finished run frees its grids into the allocator's arenas, which keep them resident:
/// without this, the next run's estimate lands on top of the last one's leftovers.
void releaseFreedMemory();

/// \throw ResourceLimit, with both figures and a remedy in the message, when @a estimate
/// (bytes) exceeds @a budget (bytes; 0 = memoryBudgetOrDefault). @a voxelSize (world units)
/// is named in the message.
void checkMemoryBudget(size_t estimate, size_t budget, double voxelSize);

}  // namespace nuoffset
