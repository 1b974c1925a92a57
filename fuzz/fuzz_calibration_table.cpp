// libFuzzer target: calibration tables (parse, build the model, interpolate).
#include <cstdint>
#include <string>

#include "nuoffset/errors.h"
#include "nuoffset/shape/calibration_table.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const nuoffset::TableShape t(nuoffset::parseCalibrationTable(
        std::string(reinterpret_cast<const char*>(data), size), "fuzz.csv", nuoffset::Unit::Inch));
    const auto d = *t.domain();
    (void)t.at({(d.xMin + d.xMax) / 2, d.yMin, 0}).support({1, 0, -1});
    (void)t.beamAngle({d.xMax + 1, d.yMax + 1, 0});
  } catch (const nuoffset::BadInput&) {
  }
  return 0;
}
