#include "nuoffset/memory.h"

#include <sys/resource.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <string>

#include "nuoffset/errors.h"

namespace nuoffset {

size_t availableMemoryBytes() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  size_t kb = 0;
  std::string unit;
  while (in >> key >> kb >> unit)
    if (key == "MemAvailable:") return kb * 1024;
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? size_t(pages) * size_t(page) : size_t(8) << 30;
}

size_t memoryBudgetOrDefault(size_t budget) {
  return budget ? budget : size_t(0.9 * double(availableMemoryBytes()));
}

size_t peakRssBytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return size_t(u.ru_maxrss) * 1024;
}

namespace {

std::string gib(size_t bytes) {
  std::ostringstream os;
  os.precision(3);
  os << double(bytes) / double(size_t(1) << 30) << " GiB";
  return os.str();
}

}  // namespace

void checkMemoryBudget(size_t estimate, size_t budget, double voxelSize) {
  budget = memoryBudgetOrDefault(budget);
  if (estimate <= budget) return;
  std::ostringstream os;
  os << "the job needs about " << gib(estimate) << " at voxel " << voxelSize
     << " but the memory budget is " << gib(budget)
     << "; use a larger --voxel (memory grows as 1/voxel^2) or raise --memory-budget";
  throw ResourceLimit(os.str());
}

void releaseFreedMemory() {
#if defined(__GLIBC__)
  ::malloc_trim(0);
#endif
}

}  // namespace nuoffset
