// Sampled cure profiles: exact support from the samples, Minkowski interpolation, agreement
// with the analytic model they were sampled from, refusal of bad files.
#include <gtest/gtest.h>

#include <cmath>

#include "helpers/oracle.h"
#include "helpers/sampled_oracle.h"
#include "nuoffset/errors.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/shape/sampled_profiles.h"

using namespace nuoffset;

namespace {

const Vec3 kDirections[] = {{1, 0, 0},  {-1, 0, 0},         {0, 1, 0},          {0, -1, 0},
                            {0, 0, -1}, {0.6, 0.48, -0.64}, {-0.3, 0.8, -0.52}, {0.2, -0.1, 0.97}};

oracle::SampledGrid cornerGrid(int n) {
  return oracle::sampledGalvo(oracle::viperPro(), {13.5, 14.0, 14.5, 15.0}, {11.0, 12.0, 12.5}, n);
}

std::string refusal(const std::string& text) {
  try {
    parseSampledProfiles(text, "bad.csv", Unit::Inch);
  } catch (const BadInput& e) {
    return e.what();
  }
  ADD_FAILURE() << "accepted:\n" << text;
  return "";
}

}  // namespace

TEST(SampledProfiles, SupportIsTheInterpolatedMaximumOverTheSamples) {
  const oracle::SampledGrid g = cornerGrid(12);
  const SampledShape shape(parseSampledProfiles(g.csv(), "corner.csv", Unit::Inch));
  double worst = 0;
  for (const Vec3 v : {Vec3{13.5, 11, 0}, Vec3{14.2, 11.7, 0}, Vec3{14.99, 12.4, 0},
                       Vec3{14.5, 12.0, 0}, Vec3{13.77, 12.3, 0}})
    for (const Vec3& d : kDirections) {
      const Vec3 n = normalize(d);
      const LocalShape E = shape.at(v);
      worst = std::max(worst, std::fabs(E.support(n) - g.support(v, n)));
      // The support point attains the support and scales and reflects with the shape.
      EXPECT_NEAR(dot(n, E.supportPoint(n)), E.support(n), 1e-15);
      EXPECT_NEAR(E.scaled(250).support(n), 250 * E.support(n), 1e-12);
      EXPECT_NEAR(E.reflected().support(n), E.support(-n), 1e-15);
      EXPECT_NEAR(dot(n, E.reflected().supportPoint(n)), E.support(-n), 1e-15);
    }
  EXPECT_LT(worst, 1e-15);
  EXPECT_TRUE(shape.at({14, 12, 0}).reflected().keepsAbove());
  EXPECT_FALSE(shape.at({14, 12, 0}).semiAxes());
  EXPECT_THROW(shape.at({14, 12, 0}).sliceAt(0.001), BadInput);
}

TEST(SampledProfiles, DenseSamplesReproduceTheAnalyticShape) {
  // The hull of the samples is inscribed: its support falls short by about
  // extent * (1 - cos(pi / 2n)) at most.
  const oracle::Machine m = oracle::viperPro();
  const oracle::SampledGrid g = cornerGrid(24);
  const SampledShape shape(parseSampledProfiles(g.csv(), "dense.csv", Unit::Inch));
  double worst = 0;
  for (const Vec3 v : {Vec3{13.5, 11, 0}, Vec3{14.5, 12.0, 0}, Vec3{15, 12.5, 0}})
    for (const Vec3& d : kDirections) {
      if (d.z > 0) continue;
      const Vec3 n = normalize(d);
      const double e = oracle::support(m, v, n) - shape.support(v, n);
      EXPECT_GE(e, -1e-12);  // never outside the analytic shape
      worst = std::max(worst, e);
    }
  std::printf("[sampled n=24 at nodes] support short of the analytic by at most %.2g in\n", worst);
  EXPECT_LT(worst, 0.015 * (1 - std::cos(M_PI / 48)) * 1.5);
  EXPECT_NEAR(shape.beamAngle({15, 12.5, 0}) * 180 / M_PI, 32.6, 0.5);
}

TEST(SampledProfiles, MakeTableWritesTheModelsBoundary) {
  const MachineProfile p = loadMachineProfile("viper-pro-like");
  const auto galvo = makeCureShape(p, false);
  const SampledShape shape(parseSampledProfiles(
      formatSampledProfiles(*galvo, p.platformSize(), 5.0, 12, 48), "made.csv", p.unit));
  const oracle::Machine m = oracle::viperPro();
  double worst = 0;
  for (const Vec3 v : {Vec3{-15, -12.5, 0}, Vec3{0, 0, 0}, Vec3{15, 12.5, 0}})
    for (const Vec3& d : kDirections)
      if (d.z <= 0)
        worst = std::max(
            worst, std::fabs(oracle::support(m, v, normalize(d)) - shape.support(v, normalize(d))));
  std::printf("[make-table --profiles 12 x 48] worst support error %.2g in\n", worst);
  EXPECT_LT(worst, 1e-4);  // 12 rings x 48: an inscribed net of 7.5 degree steps
}

TEST(SampledProfiles, BadFilesAreRefused) {
  const std::string head = "x,y,px,py,pz\n";
  auto node = [](double x, double y, double pz) {
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "%g,%g,0.005,0,0\n%g,%g,-0.005,0,0\n%g,%g,0,0.005,0\n%g,%g,0,0,%g\n", x, y, x, y,
                  x, y, x, y, pz);
    return std::string(buf);
  };
  const std::string good = node(0, 0, -0.015) + node(1, 0, -0.015) + node(0, 1, -0.015);
  struct Case {
    std::string text, expect;
  };
  const Case cases[] = {
      {"", "empty table"},
      {"x,y,px,py\n", "missing column 'pz'"},
      {head, "no samples"},
      {head + good + node(1, 1, 0.002), "lies above the drawn surface"},
      {head + good, "node (x 1, y 1) is missing"},
      {head + good + "1,1,0.005,0,0\n1,1,0,0,-0.01\n", "needs at least 4 samples"},
      {head + good + node(1, 1, 0).substr(0, 9) + "\n", "expected 5"},
      {head + good + "1,1,inf,0,0\n", "not a finite number"},
      {head + good + node(1, 1, 0), "span no volume"},
      {head + node(0, 0, -1) + node(0, 1, -1), "at least 2 distinct"},
  };
  for (const Case& c : cases) {
    const std::string msg = refusal(c.text);
    EXPECT_NE(msg.find("bad.csv"), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.expect), std::string::npos) << "expected '" << c.expect << "' in: " << msg;
  }
}
