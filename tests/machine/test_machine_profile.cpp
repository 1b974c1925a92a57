#include <gtest/gtest.h>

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
  const std::string base =
      R"({"units":"in","mirror_height":30,"beam_radius":0.005,"cure_depth":0.015,"platform":{"x":10,"y":10})";
  auto refused = [](const std::string& text, const std::string& needle) {
    try {
      parseMachineProfile(text, "m.json");
    } catch (const BadInput& e) {
      return std::string(e.what()).find(needle) != std::string::npos;
    }
    return false;
  };
  EXPECT_NO_THROW(parseMachineProfile(base + "}", "m.json"));
  EXPECT_TRUE(refused(
      R"({"units":"in","mirror_height":30,"beam_radius":0,"cure_depth":0.015,"platform":{"x":10,"y":10}})",
      "beam_radius"));
  EXPECT_TRUE(refused(
      R"({"units":"in","mirror_height":30,"beam_radius":-0.1,"cure_depth":0.015,"platform":{"x":10,"y":10}})",
      "beam_radius"));
  EXPECT_TRUE(refused(
      R"({"units":"in","mirror_height":30,"beam_radius":0.005,"cure_depth":0,"platform":{"x":10,"y":10}})",
      "cure_depth"));
  EXPECT_TRUE(refused(
      R"({"units":"in","mirror_height":-3,"beam_radius":0.005,"cure_depth":0.015,"platform":{"x":10,"y":10}})",
      "mirror"));
  EXPECT_TRUE(refused(base + R"(,"colour":3})", "unknown key 'colour'"));
  EXPECT_TRUE(refused(
      R"({"mirror_height":30,"beam_radius":0.005,"cure_depth":0.015,"platform":{"x":10,"y":10}})",
      "units"));
  EXPECT_TRUE(refused("{not json", "not valid JSON"));
  EXPECT_TRUE(refused(
      R"({"units":"in","mirror_height":30,"beam_radius":"a","cure_depth":0.015,"platform":{"x":10,"y":10}})",
      "beam_radius"));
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
