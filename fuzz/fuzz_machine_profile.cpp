// libFuzzer target: machine profile JSON (parse, validate, build the cure shape).
#include <cstdint>
#include <string>

#include "nuoffset/errors.h"
#include "nuoffset/machine/machine_profile.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const nuoffset::MachineProfile p = nuoffset::parseMachineProfile(
        std::string(reinterpret_cast<const char*>(data), size), "fuzz.json");
    auto shape = nuoffset::makeCureShape(p, false);
    (void)shape->at({p.platformX / 2, p.platformY / 2, 0}).support({1, 0, 0});
  } catch (const nuoffset::BadInput&) {
  }
  return 0;
}
