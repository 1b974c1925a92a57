// libFuzzer target: sampled cure profiles (parse, build the model, support queries).
#include <cstdint>
#include <string>

#include "nuoffset/errors.h"
#include "nuoffset/shape/sampled_profiles.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const nuoffset::SampledShape s(nuoffset::parseSampledProfiles(
        std::string(reinterpret_cast<const char*>(data), size), "fuzz.csv", nuoffset::Unit::Inch));
    const auto d = *s.domain();
    const nuoffset::LocalShape E = s.at({(d.xMin + d.xMax) / 2, (d.yMin + d.yMax) / 2, 0});
    (void)E.reflected().scaled(100).supportPoint({0.3, -0.2, 0.9});
    (void)E.extent();
    (void)s.beamAngle({d.xMin, d.yMax, 0});
  } catch (const nuoffset::BadInput&) {
  }
  return 0;
}
