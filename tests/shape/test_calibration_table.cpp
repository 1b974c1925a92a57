// Calibration tables: parsing, refusal of bad tables, interpolation against the analytic model.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "helpers/oracle.h"
#include "nuoffset/errors.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/shape/calibration_table.h"

using namespace nuoffset;

namespace {

const Vec3 kDirections[] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                            {0, -1, 0}, {0, 0, -1}, {0.6, 0.48, -0.64}};

TableShape analyticTable(double spacing) {
  const MachineProfile p = loadMachineProfile("viper-pro-like");
  const auto galvo = makeCureShape(p, false);
  return TableShape(parseCalibrationTable(formatCalibrationTable(*galvo, p.platformSize(), spacing),
                                          "analytic.csv", p.unit));
}

std::string expectRefused(const std::string& text) {
  try {
    parseCalibrationTable(text, "bad.csv", Unit::Inch);
  } catch (const BadInput& e) {
    return e.what();
  }
  ADD_FAILURE() << "accepted:\n" << text;
  return "";
}

}  // namespace

TEST(CalibrationTable, NodesReproduceTheAnalyticModel) {
  const TableShape t = analyticTable(1.0);
  EXPECT_EQ(t.table().xs.size(), 31u);
  EXPECT_EQ(t.table().ys.size(), 26u);
  const oracle::Machine m = oracle::viperPro();
  double worst = 0;
  for (const Vec3 v : {Vec3{-15, -12.5, 0}, Vec3{15, 12.5, 0}, Vec3{0, 0, 0}, Vec3{7, -2.5, 0}})
    for (const Vec3& n : kDirections) {
      const double e = std::fabs(t.support(v, normalize(n)) - oracle::support(m, v, normalize(n)));
      if (e > 1e-9) std::printf("  at (%g, %g) n (%g %g %g): %.3g\n", v.x, v.y, n.x, n.y, n.z, e);
      worst = std::max(worst, e);
    }
  std::printf("[table nodes] worst support error %.3g in\n", worst);
  EXPECT_LT(worst, 1e-9);  // 10 significant digits in the file
}

TEST(CalibrationTable, BilinearBetweenNodesIsCloseToAnalytic) {
  // The beam axis is smooth in (x, y); bilinear interpolation at 1 in spacing errs by about
  // spacing^2 / 8 times its curvature: far below a voxel.
  const TableShape t = analyticTable(1.0);
  const oracle::Machine m = oracle::viperPro();
  double worst = 0;
  for (double x = -14.75; x < 15; x += 1.5)
    for (double y = -12.25; y < 12.5; y += 1.5)
      for (const Vec3& n : kDirections)
        worst = std::max(worst, std::fabs(t.support({x, y, 0}, normalize(n)) -
                                          oracle::support(m, {x, y, 0}, normalize(n))));
  std::printf("[table between nodes] worst support error %.3g in\n", worst);
  EXPECT_LT(worst, 2e-6);
  EXPECT_GT(worst, 0.0);  // interpolated, not looked up in the analytic model
}

TEST(CalibrationTable, InterpolatesLinearlyAlongAnEdge) {
  // Two nodes in x, c from 0.010 to 0.020: halfway the depth is exactly 0.015.
  const std::string text =
      "x,y,a,b,c,tilt_deg,azimuth_deg\n"
      "0,0,0.005,0.005,0.010,0,0\n2,0,0.005,0.005,0.020,0,0\n"
      "0,1,0.005,0.005,0.010,0,0\n2,1,0.005,0.005,0.020,0,0\n";
  const TableShape t(parseCalibrationTable(text, "edge.csv", Unit::Inch));
  EXPECT_NEAR(t.at({1, 0.5, 0}).depth(), 0.015, 1e-15);
  EXPECT_NEAR(t.at({0.5, 0.2, 0}).depth(), 0.0125, 1e-15);
  EXPECT_NEAR(t.at({1, 0.5, 0}).support({1, 0, 0}), 0.005, 1e-15);
  EXPECT_NEAR(t.beamAngle({1, 0.5, 0}), 0.0, 1e-15);
}

TEST(CalibrationTable, AnglesAndVectorsAgreeAndUnitsConvert) {
  // tilt 30 deg toward azimuth 45 deg, given in mm and read for an inch machine.
  const double th = M_PI / 6, ph = M_PI / 4;
  const Vec3 W{std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)};
  std::string angles = "# unit: mm\nx,y,a,b,c,tilt_deg,azimuth_deg\n",
              vectors =
                  "# unit: mm\nx , Y,a,b,c,"
                  "wx,wy,wz\n";
  for (double y : {0.0, 25.4})
    for (double x : {0.0, 25.4}) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "%g,%g,0.127,0.127,0.381,30,45\n", x, y);
      angles += buf;
      std::snprintf(buf, sizeof buf, "%g,%g,0.127,0.127,0.381,%.17g,%.17g,%.17g\n", x, y, W.x, W.y,
                    W.z);
      vectors += buf;
    }
  const TableShape a(parseCalibrationTable(angles, "angles.csv", Unit::Inch));
  const TableShape v(parseCalibrationTable(vectors, "vectors.csv", Unit::Inch));
  EXPECT_NEAR(a.table().xs.back(), 1.0, 1e-15);
  const auto A = oracle::axesOf(0.005, 0.005, 0.015, W);
  for (const Vec3& n : kDirections) {
    EXPECT_NEAR(a.support({0.3, 0.6, 0}, normalize(n)), v.support({0.3, 0.6, 0}, normalize(n)),
                1e-15);
    EXPECT_NEAR(a.support({0.3, 0.6, 0}, normalize(n)), oracle::supportOfAxes(A, normalize(n)),
                1e-12);
  }
  EXPECT_NEAR(a.beamAngle({0.5, 0.5, 0}), th, 1e-12);
}

TEST(CalibrationTable, PartsOutsideTheTableAreRefused) {
  const std::string text =
      "x,y,a,b,c,wx,wy,wz\n-1,-1,0.005,0.005,0.015,0,0,1\n1,-1,0.005,0.005,0.015,0,0,1\n"
      "-1,1,0.005,0.005,0.015,0,0,1\n1,1,0.005,0.005,0.015,0,0,1\n";
  const TableShape t(parseCalibrationTable(text, "small.csv", Unit::Inch));
  Box3 inside;
  inside.expand({-0.5, -0.5, 0});
  inside.expand({1, 1, 1});
  EXPECT_NO_THROW(t.checkCovers(inside, "part.stl"));
  Box3 outside = inside;
  outside.expand({1.2, 0, 0});
  try {
    t.checkCovers(outside, "part.stl");
    ADD_FAILURE() << "not refused";
  } catch (const BadInput& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("part.stl"), std::string::npos) << msg;
    EXPECT_NE(msg.find("small.csv"), std::string::npos) << msg;
  }
}

TEST(CalibrationTable, BadTablesAreRefusedWithLineAndReason) {
  const std::string head = "x,y,a,b,c,wx,wy,wz\n";
  const std::string row00 = "0,0,0.005,0.005,0.015,0,0,1\n",
                    row10 = "1,0,0.005,0.005,0.015,0,0,1\n",
                    row01 = "0,1,0.005,0.005,0.015,0,0,1\n",
                    row11 = "1,1,0.005,0.005,0.015,0,0,1\n";
  struct Case {
    std::string text, expect;
  };
  const Case cases[] = {
      {"", "empty table"},
      {"# only a comment\n", "empty table"},
      {head, "no rows"},
      {"x,y,a,b,c\n0,0,1,1,1\n", "beam direction"},
      {"x,y,a,b,c,wx,wy,wz,tilt_deg\n", "not both"},
      {"x,y,a,b,c,wx,wy\n0,0,1,1,1,0,0\n", "missing column 'wz'"},
      {"x,y,a,b,c,wx,wy,wz,temp\n0,0,1,1,1,0,0,1,20\n", "unknown column 'temp'"},
      {"x,x,a,b,c,wx,wy,wz\n", "appears twice"},
      {head + row00 + "1,0,0.005,0.005\n", "line 3: expected 8"},
      {head + row00 + "1,0,0.005,abc,0.015,0,0,1\n", "line 3: column 'b': 'abc'"},
      {head + row00 + "1,0,0.005,nan,0.015,0,0,1\n", "not a finite number"},
      {head + row00 + "1,0,0.005,1e999,0.015,0,0,1\n", "not a finite number"},
      {head + row00 + row10 + row01 + "1,1,0.005,0.005,-0.015,0,0,1\n", "line 5: 'c' must be"},
      {head + row00 + row10 + row01 + "1,1,0.005,0.005,0.015,0,0,-1\n", "point up"},
      {head + row00 + row10 + row01 + "1,1,0.005,0.005,0.015,0,0,0\n", "point up"},
      {head + row00 + row10 + row01 + row11 + row00,
       "line 6: duplicate node (x 0, y 0), first "
       "given on line 2"},
      {head + row00 + row10 + row01, "node (x 1, y 1) is missing"},
      {head + row00 + row10, "at least 2 distinct"},
      {"# unit: furlong\n" + head, "line 1: unknown unit"},
      {"x,y,a,b,c,tilt_deg,azimuth_deg\n0,0,1,1,1,90,0\n", "'tilt_deg' must lie in [0, 90)"},
      {std::string("x,y\0,a", 6), "NUL"},
  };
  for (const Case& c : cases) {
    const std::string msg = expectRefused(c.text);
    EXPECT_NE(msg.find("bad.csv"), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.expect), std::string::npos) << "expected '" << c.expect << "' in: " << msg;
  }
  EXPECT_THROW(readCalibrationTable("/nonexistent/table.csv", Unit::Inch), BadInput);
}

TEST(CalibrationTable, MachineProfileNamesTheTableRelativeToItself) {
  const MachineProfile p = parseMachineProfile(
      R"({"units":"in","mirror_height":30,"beam_radius":0.005,"cure_depth":0.015,)"
      R"("platform":{"x":30,"y":25},"calibration_table":"t.csv"})",
      "/etc/machine.json");
  EXPECT_EQ(p.calibrationTable, "/etc/t.csv");
  EXPECT_THROW(parseMachineProfile(
                   R"({"units":"in","mirror_height":30,"beam_radius":0.005,"cure_depth":0.015,)"
                   R"("platform":{"x":30,"y":25},"calibration_table":"t.csv",)"
                   R"("refraction_index":1.5})",
                   "m.json"),
               BadInput);
  EXPECT_THROW(parseMachineProfile(
                   R"({"units":"in","mirror_height":30,"beam_radius":0.005,"cure_depth":0.015,)"
                   R"("platform":{"x":30,"y":25},"calibration_table":7})",
                   "m.json"),
               BadInput);
}
