#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "nuoffset/errors.h"
#include "nuoffset/machine/machine_profile.h"

using namespace nuoffset;

TEST(MachineProfile, BuiltInsLoadWithTheirUnits) {
  for (const char* name : {"paper-example", "viper-hr-like", "viper-pro-like"}) {
    const MachineProfile p = loadMachineProfile(name);
    EXPECT_EQ(p.name, name);
    EXPECT_EQ(p.unit, Unit::Inch);
    EXPECT_DOUBLE_EQ(p.beamRadius, 0.005);
    EXPECT_DOUBLE_EQ(p.cureDepth, 0.015);
  }
  EXPECT_DOUBLE_EQ(loadMachineProfile("viper-pro-like").mirrorHeight, 30.53);
  EXPECT_DOUBLE_EQ(loadMachineProfile("paper-example").mirrorHeight, 13.7);
}

TEST(MachineProfile, UnknownNameListsTheBuiltIns) {
  try {
    loadMachineProfile("no-such-machine");
    FAIL();
  } catch (const BadInput& e) {
    EXPECT_NE(std::string(e.what()).find("viper-pro-like"), std::string::npos);
  }
}

TEST(MachineProfile, BadValuesNameTheField) {
  const nlohmann::json base = nlohmann::json::parse(
      R"({"units":"in","mirror_height":30,"beam_radius":0.005,"cure_depth":0.015,"platform":{"x":10,"y":10}})");
  auto refused = [](const std::string& text, const std::string& needle) {
    try {
      parseMachineProfile(text, "m.json");
    } catch (const BadInput& e) {
      return std::string(e.what()).find(needle) != std::string::npos;
    }
    return false;
  };
  // The base profile with one field set to a value (or removed, for null).
  auto with = [&](const char* key, const nlohmann::json& value) {
    nlohmann::json j = base;
    if (value.is_null())
      j.erase(key);
    else
      j[key] = value;
    return j.dump();
  };
  EXPECT_NO_THROW(parseMachineProfile(base.dump(), "m.json"));
  EXPECT_TRUE(refused(with("beam_radius", 0), "beam_radius"));
  EXPECT_TRUE(refused(with("beam_radius", -0.1), "beam_radius"));
  EXPECT_TRUE(refused(with("beam_radius", "a"), "beam_radius"));
  EXPECT_TRUE(refused(with("cure_depth", 0), "cure_depth"));
  EXPECT_TRUE(refused(with("mirror_height", -3), "mirror"));
  EXPECT_TRUE(refused(with("colour", 3), "unknown key 'colour'"));
  EXPECT_TRUE(refused(with("units", nullptr), "units"));
  EXPECT_TRUE(refused("{not json", "not valid JSON"));
}

TEST(MachineProfile, OverridesApplyAndAreValidated) {
  ProfileOverrides o;
  o.cureDepth = 0.02;
  const MachineProfile p = applyOverrides(loadMachineProfile("viper-pro-like"), o);
  EXPECT_DOUBLE_EQ(p.cureDepth, 0.02);
  o.beamRadius = std::nan("");
  EXPECT_THROW(applyOverrides(p, o), BadInput);
}

TEST(Units, ScaleBetweenInchAndMillimetre) {
  EXPECT_DOUBLE_EQ(unitScale(Unit::Inch, Unit::Millimetre), 25.4);
  EXPECT_DOUBLE_EQ(unitScale(Unit::Millimetre, Unit::Inch), 1 / 25.4);
  EXPECT_THROW(parseUnit("furlong"), BadInput);
}
