// Measured and refracted cure models through the whole pipeline: calibration tables against
// the analytic model, a table with varying cure depth, refraction by Snell's law.
#include <gtest/gtest.h>

#include <openvdb/tools/Interpolation.h>

#include <algorithm>
#include <cstdio>

#include "helpers/mesh_checks.h"
#include "helpers/oracle.h"
#include "helpers/sampled_oracle.h"
#include "helpers/toolpath_stats.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/pipeline/compensate.h"
#include "nuoffset/pipeline/evaluate.h"
#include "nuoffset/shape/calibration_table.h"
#include "nuoffset/shape/galvo_shape.h"
#include "nuoffset/shape/sampled_profiles.h"

using namespace nuoffset;

namespace {

constexpr double kVoxel = 0.004;  // inches
const oracle::Box kCorner{{14.4, 11.9, 0.5}, {1, 1, 1}, 0};

CompensateResult runBox(const oracle::Box& b, const CureShape& shape, bool keep = false) {
  CompensateOptions o;
  o.voxelSize = kVoxel;
  o.keepGrids = keep;
  return compensate(makeBox(b.centre, b.size, b.rotateDegrees), shape, o);
}

/// Whether @a v is on a face of the box toolpath: farther than 3 voxels from every other
/// face plane of the exact erosion given by its six face terms @a faces.
bool onFace(std::array<double, 6> faces) {
  std::sort(faces.begin(), faces.end());
  return faces[4] < -3 * kVoxel;
}

/// phi_H of the box for a support function sigma(v, n): max_i n_i.v - d_i + sigma(v, n_i).
template <class Sigma>
std::array<double, 6> boxFaces(const oracle::Box& b, const Vec3& v, Sigma sigma) {
  const auto n = b.normals();
  const auto d = b.offsets();
  std::array<double, 6> f{};
  for (int i = 0; i < 6; ++i) f[i] = dot(n[i], v) - d[i] + sigma(v, n[i]);
  return f;
}

}  // namespace

TEST(CureModels, CalibrationTableReproducesTheAnalyticCompensation) {
  const MachineProfile p = loadMachineProfile("viper-pro-like");
  const auto galvo = makeCureShape(p, false);
  const TableShape table(parseCalibrationTable(
      formatCalibrationTable(*galvo, p.platformSize(), 1.0), "analytic_1in.csv", p.unit));
  const CompensateResult analytic = runBox(kCorner, *galvo, true);
  const CompensateResult measured = runBox(kCorner, table);

  // Every face vertex of the table's toolpath, looked up in the analytic toolpath's level set
  // (same lattice): the distance between the two compensations there.
  openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> sampler(
      *analytic.toolpathGrid);
  const oracle::Machine m = oracle::viperPro();
  size_t faceVertices = 0;
  double worst = 0, worstOracle = 0;
  for (const Vec3& v : measured.toolpath.vertices) {
    if (!onFace(oracle::boxToolpathFaces(m, kCorner, v))) continue;
    ++faceVertices;
    worst = std::max(worst, std::fabs(sampler.wsSample(openvdb::Vec3d(v.x, v.y, v.z))) / kVoxel);
    worstOracle = std::max(worstOracle, std::fabs(oracle::boxToolpath(m, kCorner, v)) / kVoxel);
  }
  std::printf(
      "[table vs analytic] %zu face vertices: max %.4f voxel from the analytic toolpath, %.4f "
      "voxel from the exact erosion\n",
      faceVertices, worst, worstOracle);
  EXPECT_GT(faceVertices, 1000u);
  EXPECT_LE(worst, 0.05);
  EXPECT_LE(worstOracle, 0.1);
  EXPECT_EQ(checks::watertightOutward(measured.toolpath), "");
}

TEST(CureModels, VaryingCureDepthRaisesTheBottomByTheInterpolatedShape) {
  // Nodes at x 13.5, 14.0, 14.5, 15.0 and y 11.0, 12.0, 12.5; cure depth rising linearly
  // from 0.012 in to 0.018 in across x, beam axes of the analytic galvo model.
  const oracle::Machine m = oracle::viperPro();
  const std::vector<double> xs{13.5, 14.0, 14.5, 15.0}, ys{11.0, 12.0, 12.5};
  auto depthAt = [&](double x) {
    return 0.012 + 0.006 * (x - xs.front()) / (xs.back() - xs.front());
  };
  auto beamAt = [&](double x, double y) { return oracle::axes(m, {x, y, 0})[2] / m.c; };
  std::string text = "x,y,a,b,c,wx,wy,wz\n";
  for (double y : ys)
    for (double x : xs) {
      const Vec3 W = beamAt(x, y);
      char buf[256];
      std::snprintf(buf, sizeof buf, "%.17g,%.17g,0.005,0.005,%.17g,%.17g,%.17g,%.17g\n", x, y,
                    depthAt(x), W.x, W.y, W.z);
      text += buf;
    }
  const TableShape table(parseCalibrationTable(text, "rising_depth.csv", Unit::Inch));

  // The interpolated shape, computed here from the node values (bilinear, W renormalized).
  auto sigma = [&](const Vec3& v, const Vec3& n) {
    const size_t i = std::min<size_t>(std::upper_bound(xs.begin(), xs.end(), v.x) - xs.begin() - 1,
                                      xs.size() - 2);
    const size_t j = std::min<size_t>(std::upper_bound(ys.begin(), ys.end(), v.y) - ys.begin() - 1,
                                      ys.size() - 2);
    const double s = (v.x - xs[i]) / (xs[i + 1] - xs[i]), t = (v.y - ys[j]) / (ys[j + 1] - ys[j]);
    const Vec3 W = normalize(
        beamAt(xs[i], ys[j]) * ((1 - s) * (1 - t)) + beamAt(xs[i + 1], ys[j]) * (s * (1 - t)) +
        beamAt(xs[i], ys[j + 1]) * ((1 - s) * t) + beamAt(xs[i + 1], ys[j + 1]) * (s * t));
    const double c = depthAt(xs[i]) * (1 - s) + depthAt(xs[i + 1]) * s;  // linear in x
    return oracle::supportOfAxes(oracle::axesOf(0.005, 0.005, c, W), n);
  };
  const CompensateResult r = runBox(kCorner, table);
  size_t bottom = 0;
  double worst = 0, lowRise = HUGE_VAL, highRise = -HUGE_VAL;
  for (const Vec3& v : r.toolpath.vertices) {
    const auto f = boxFaces(kCorner, v, sigma);
    if (!onFace(f)) continue;
    const double e = std::fabs(*std::max_element(f.begin(), f.end())) / kVoxel;
    worst = std::max(worst, e);
    if (std::fabs(v.z - 0.012) < 0.01) {  // the bottom face
      ++bottom;
      const double rise = v.z - (kCorner.centre.z - kCorner.size.z / 2);
      lowRise = std::min(lowRise, rise), highRise = std::max(highRise, rise);
    }
  }
  std::printf(
      "[rising cure depth] %zu bottom vertices, bottom rise %.5f to %.5f in; worst face "
      "deviation from the interpolated-shape support formula %.4f voxel\n",
      bottom, lowRise, highRise, worst);
  EXPECT_GT(bottom, 1000u);
  EXPECT_LE(worst, 0.1);
  // The rise follows the depth across the part: about 0.0036 in more at +x than at -x.
  EXPECT_GT(highRise - lowRise, 0.003);
  EXPECT_EQ(checks::watertightOutward(r.toolpath), "");
}

TEST(CureModels, RefractionFollowsSnellThroughThePipeline) {
  MachineProfile p = loadMachineProfile("viper-pro-like");
  const auto plain = makeCureShape(p, false);
  ProfileOverrides one;
  one.refractionIndex = 1.0;
  const auto same = makeCureShape(applyOverrides(p, one), false);
  const CompensateResult a = runBox(kCorner, *plain), b = runBox(kCorner, *same);
  EXPECT_EQ(a.toolpath.vertices.size(), b.toolpath.vertices.size());
  size_t differing = 0;
  for (size_t i = 0; i < std::min(a.toolpath.vertices.size(), b.toolpath.vertices.size()); ++i) {
    const Vec3 d = a.toolpath.vertices[i] - b.toolpath.vertices[i];
    differing += (d.x != 0 || d.y != 0 || d.z != 0);
  }
  EXPECT_EQ(differing, 0u) << "n = 1 must be no refraction";

  ProfileOverrides resin;
  resin.refractionIndex = 1.5;
  const auto bent = makeCureShape(applyOverrides(p, resin), false);
  const CompensateResult r = runBox(kCorner, *bent);
  oracle::Machine m = oracle::viperPro();
  m.refraction = 1.5;
  const auto s = checks::toolpathErrors(
      r.toolpath, kVoxel, [&](const Vec3& v) { return oracle::boxToolpath(m, kCorner, v); },
      [&](const Vec3& v) { return onFace(oracle::boxToolpathFaces(m, kCorner, v)); });
  // The unrefracted oracle must not fit: refraction moves the +x wall by a visible amount.
  const auto unrefracted = checks::toolpathErrors(
      r.toolpath, kVoxel,
      [&](const Vec3& v) { return oracle::boxToolpath(oracle::viperPro(), kCorner, v); },
      [&](const Vec3& v) { return onFace(oracle::boxToolpathFaces(m, kCorner, v)); });
  std::printf(
      "[refraction n = 1.5] faces: max %.4f voxel from the Snell oracle, %.4f voxel from the "
      "unrefracted one\n",
      s.faceMax, unrefracted.faceMax);
  EXPECT_GT(s.faceVertices, 1000u);
  EXPECT_LE(s.faceMax, 0.1);
  EXPECT_GT(unrefracted.faceMax, 0.2);
}

TEST(CureModels, SampledProfilesErodeToTheirExactToolpath) {
  // Profiles sampled from the analytic shape (here, independently of the library) around the
  // corner box; the toolpath's faces against the support of the samples themselves.
  const oracle::SampledGrid g = oracle::sampledGalvo(oracle::viperPro(), {13.5, 14.0, 14.5, 15.0},
                                                     {11.0, 11.5, 12.0, 12.5}, 10);
  const SampledShape shape(parseSampledProfiles(g.csv(), "corner_profiles.csv", Unit::Inch));
  const oracle::Box box{{14.4, 11.9, 0.35}, {0.7, 0.7, 0.7}, 0};
  const CompensateResult r = runBox(box, shape);
  const oracle::Machine m = oracle::viperPro();
  auto sigma = [&](const Vec3& v, const Vec3& n) { return g.support(v, n); };
  size_t faceVertices = 0;
  double worst = 0, worstAnalytic = 0;
  for (const Vec3& v : r.toolpath.vertices) {
    const auto f = boxFaces(box, v, sigma);
    if (!onFace(f)) continue;
    ++faceVertices;
    worst = std::max(worst, std::fabs(*std::max_element(f.begin(), f.end())) / kVoxel);
    worstAnalytic = std::max(worstAnalytic, std::fabs(oracle::boxToolpath(m, box, v)) / kVoxel);
  }
  std::printf(
      "[sampled profiles] %zu face vertices: max %.4f voxel from the samples' exact erosion, "
      "%.4f voxel from the analytic one; %zu samples per exact voxel\n",
      faceVertices, worst, worstAnalytic, r.erode.samples / std::max<size_t>(1, r.erode.exact));
  EXPECT_GT(faceVertices, 1000u);
  EXPECT_LE(worst, 0.1);
  EXPECT_LE(worstAnalytic, 0.2);  // the inscribed hull (18 degree net) is short by < 0.05 voxel
  EXPECT_EQ(checks::watertightOutward(r.toolpath), "");
}

TEST(CureModels, SampledProfilesCompensationRemovesTheError) {
  // evaluate() with the sampled model as the truth: its toolpath, simulated by the dilation
  // with the same (reflected) sampled shapes, reproduces the part on its faces; the uniform
  // platform-centre bullet (today's practice) does not.
  const oracle::SampledGrid g =
      oracle::sampledGalvo(oracle::viperPro(), {13.5, 14.25, 15.0}, {11.0, 11.75, 12.5}, 8);
  const SampledShape truth(parseSampledProfiles(g.csv(), "corner_profiles.csv", Unit::Inch));
  const UniformShape centre(BulletParams{0.005, 0.005, 0.015});
  EvaluateOptions o;
  o.compensate.voxelSize = kVoxel;
  const oracle::Box box{{14.4, 11.9, 0.3}, {0.6, 0.6, 0.6}, 0};
  const EvaluateResult r = evaluate(makeBox(box.centre, box.size, 0), truth, centre, o);
  const double comp = r.compensated.deviation.faces.maxAbs / kVoxel;
  const double uni = r.uniform.deviation.faces.maxAbs / kVoxel;
  std::printf(
      "[sampled evaluate] faces max |deviation|: uniform %.3f voxel, compensated %.4f voxel\n", uni,
      comp);
  for (const auto& t : r.timings) std::printf("  %s %.2f s\n", t.stage.c_str(), t.seconds);
  EXPECT_EQ(r.compensated.unresolved, 0u);
  EXPECT_LE(comp, 0.1);
  EXPECT_GT(uni, 0.3);
}
