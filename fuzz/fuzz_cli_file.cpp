// libFuzzer target: Common Layer Interface files (ASCII and binary).
#include <cstdint>
#include <string>

#include "nuoffset/errors.h"
#include "nuoffset/layers/cli_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const nuoffset::LayerFile f =
        nuoffset::parseCli(std::string(reinterpret_cast<const char*>(data), size), "fuzz.cli");
    for (const auto& L : f.layers)
      for (const auto& c : L.contours) (void)nuoffset::signedArea(c);
  } catch (const nuoffset::BadInput&) {
  }
  return 0;
}
