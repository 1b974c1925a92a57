/// @file units.h
/// @brief Length units of machine profiles and mesh files.
#pragma once

#include <string>

namespace nuoffset {

/// Length unit of a profile or mesh file.
enum class Unit { Inch, Millimetre };

/// Parse "in"/"inch"/"inches"/"mm"/"millimetre"/... .
/// \throw BadInput naming @a text when it is no known unit.
Unit parseUnit(const std::string& text);
/// "in" or "mm".
std::string unitName(Unit u);
/// Millimetres per unit (25.4 for inches).
double millimetresPer(Unit u);
/// Factor converting lengths in @a from to lengths in @a to.
double unitScale(Unit from, Unit to);

}  // namespace nuoffset
