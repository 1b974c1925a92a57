#include "nuoffset/units.h"

#include "nuoffset/errors.h"

namespace nuoffset {

Unit parseUnit(const std::string& t) {
  if (t == "in" || t == "inch" || t == "inches") return Unit::Inch;
  if (t == "mm" || t == "millimetre" || t == "millimeter" || t == "millimetres")
    return Unit::Millimetre;
  throw BadInput("unknown unit '" + t + "' (expected 'in' or 'mm')");
}
std::string unitName(Unit u) {
  return u == Unit::Inch ? "in" : "mm";
}
double millimetresPer(Unit u) {
  return u == Unit::Inch ? 25.4 : 1.0;
}
double unitScale(Unit from, Unit to) {
  return millimetresPer(from) / millimetresPer(to);
}

}  // namespace nuoffset
