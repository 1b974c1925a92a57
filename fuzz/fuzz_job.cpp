// libFuzzer target: platform job files (parse and validate; part files resolve against a
// folder with no parts, so validation stops at the first part's file).
#include <cstdint>
#include <string>

#include "nuoffset/errors.h"
#include "nuoffset/job/job_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const nuoffset::JobSpec s = nuoffset::parseJob(
        std::string(reinterpret_cast<const char*>(data), size), "/nonexistent-fuzz/job.json");
    (void)s.layersPath();
  } catch (const nuoffset::BadInput&) {
  }
  return 0;
}
