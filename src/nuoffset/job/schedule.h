/// @file schedule.h
/// @brief Run independent jobs in parallel as far as a memory budget allows.
#pragma once

#include <cstddef>
#include <functional>
#include <vector>

namespace nuoffset {

/// What runWithinMemoryBudget() did.
struct ScheduleStats {
  int maxConcurrent = 0;        ///< most tasks running at once
  size_t maxReservedBytes = 0;  ///< largest sum of the running tasks' estimates
};

/// Run @a task(i) once for every i in [0, bytes.size()), at most @a workers at a time and never
/// starting one while the estimates (@a bytes, each task's peak memory) of the running tasks
/// plus its own would exceed @a budget. A task whose estimate alone exceeds the budget runs
/// when nothing else does (callers refuse those beforehand). The first task that fits starts
/// next, in index order. After a task throws, no new task starts; the running ones finish and
/// the first exception is rethrown. A finished task's freed heap is given back to the system
/// (releaseFreedMemory) before its estimate is: the estimates count a task's own memory, not
/// what the allocator keeps of the last one.
ScheduleStats runWithinMemoryBudget(const std::vector<size_t>& bytes, size_t budget, int workers,
                                    const std::function<void(size_t)>& task);

}  // namespace nuoffset
