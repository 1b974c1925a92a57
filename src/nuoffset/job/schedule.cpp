#include "nuoffset/job/schedule.h"

#include <algorithm>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>

#include "nuoffset/memory.h"

namespace nuoffset {

ScheduleStats runWithinMemoryBudget(const std::vector<size_t>& bytes, size_t budget, int workers,
                                    const std::function<void(size_t)>& task) {
  ScheduleStats stats;
  const size_t n = bytes.size();
  if (n == 0) return stats;
  workers = std::max(1, std::min<int>(workers, int(n)));
  std::mutex mutex;
  std::condition_variable changed;
  std::vector<bool> started(n, false);
  size_t reserved = 0, remaining = n;
  int running = 0;
  std::exception_ptr failure;

  // Next task to start: the first not started that fits next to the running ones; npos when
  // none fits now; n when there is nothing left to start.
  auto pick = [&]() -> size_t {
    if (failure || remaining == 0) return n;
    for (size_t i = 0; i < n; ++i)
      if (!started[i] && (running == 0 || reserved + bytes[i] <= budget)) return i;
    return size_t(-1);
  };
  auto worker = [&] {
    std::unique_lock<std::mutex> lock(mutex);
    for (;;) {
      size_t i;
      changed.wait(lock, [&] { return (i = pick()) != size_t(-1); });
      if (i == n) return;
      started[i] = true;
      --remaining;
      ++running;
      reserved += bytes[i];
      stats.maxConcurrent = std::max(stats.maxConcurrent, running);
      stats.maxReservedBytes = std::max(stats.maxReservedBytes, reserved);
      lock.unlock();
      std::exception_ptr error;
      try {
        task(i);
      } catch (...) {
        error = std::current_exception();
      }
      releaseFreedMemory();  // before its estimate is returned to the budget
      lock.lock();
      --running;
      reserved -= bytes[i];
      if (error && !failure) failure = error;
      changed.notify_all();
    }
  };
  std::vector<std::thread> threads;
  for (int w = 1; w < workers; ++w) threads.emplace_back(worker);
  worker();
  for (auto& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);
  return stats;
}

}  // namespace nuoffset
