// measureMeshDeviation against the exact distance to an analytic sphere: a mesh of the
// sphere's level set, then the same mesh moved outward by a known amount.
#include <gtest/gtest.h>

#include <openvdb/tools/LevelSetSphere.h>

#include <cmath>

#include "nuoffset/volume/extract.h"
#include "nuoffset/volume/probe.h"

using namespace nuoffset;

TEST(MeshDeviation, MatchesTheExactDistanceToASphere) {
  initializeOpenVdb();
  const double voxel = 0.02, radius = 1.0;
  const openvdb::Vec3f centre(0.31f, -0.2f, 0.13f);
  auto grid = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(float(radius), centre,
                                                                       float(voxel), 4.0f);
  const TriangleMesh mesh = extractSurface(*grid);
  const Vec3 c{centre.x(), centre.y(), centre.z()};
  auto exactMax = [&](const TriangleMesh& m) {
    double worst = 0;
    for (const Vec3& p : m.vertices) worst = std::max(worst, std::fabs(length(p - c) - radius));
    return worst;
  };
  const MeshDeviation as = measureMeshDeviation(mesh, *grid);
  EXPECT_GE(as.samples, mesh.vertices.size() + mesh.triangles.size());
  std::printf("sphere mesh: measured max %.4f voxel (exact at the vertices %.4f), rms %.4f\n",
              as.max / voxel, exactMax(mesh) / voxel, as.rms / voxel);
  EXPECT_LE(as.max, 0.05 * voxel);
  for (double shift : {0.2, 0.5}) {
    TriangleMesh moved = mesh;
    for (Vec3& p : moved.vertices)
      p = c + (p - c) * ((length(p - c) + shift * voxel) / length(p - c));
    const MeshDeviation d = measureMeshDeviation(moved, *grid);
    const double exact = exactMax(moved);
    std::printf("moved out %.1f voxel: measured max %.4f, rms %.4f, exact max at vertices %.4f\n",
                shift, d.max / voxel, d.rms / voxel, exact / voxel);
    EXPECT_NEAR(d.max, exact, 0.03 * voxel);
    EXPECT_NEAR(d.rms, shift * voxel, 0.03 * voxel);
  }
}

TEST(MeshDeviation, SamplesAtASharpEdgeAreMeasuredApartVerticesIncluded) {
  // A box's convex edge x = y = 0.51 (world units; the faces x = 0.51 and y = 0.51, z free):
  // its signed distance (negative inside) and gradient, as the erosion's Hermite data, on a
  // block of voxels around the edge. One small triangle (its centroid is its one interior
  // sample) whose vertices lie 0.3 voxel outside both faces in the edge's cell: every sample
  // is a sharp-feature sample, none bounds the mesh (vertices were counted as off-feature
  // before: the feature flag was read before the distance set it, so on the rotated box at
  // 0.002 in the bound saw 0.93 voxel, a feature vertex's, where it now sees 0.55).
  initializeOpenVdb();
  const double voxel = 0.02, h = 0.51;
  auto phi = openvdb::FloatGrid::create(float(3 * voxel));
  auto normals = openvdb::Vec3SGrid::create(openvdb::Vec3s(0));
  const auto xform = openvdb::math::Transform::createLinearTransform(voxel);
  phi->setTransform(xform);
  normals->setTransform(xform->copy());
  auto pa = phi->getAccessor();
  auto na = normals->getAccessor();
  for (int i = 19; i <= 32; ++i)
    for (int j = 19; j <= 32; ++j)
      for (int k = -6; k <= 6; ++k) {
        const double dx = i * voxel - h, dy = j * voxel - h;
        double d;
        openvdb::Vec3s n;
        if (dx > 0 && dy > 0) {
          d = std::hypot(dx, dy);
          n = openvdb::Vec3s(float(dx / d), float(dy / d), 0.f);
        } else {
          d = std::max(dx, dy);
          n = dx >= dy ? openvdb::Vec3s(1, 0, 0) : openvdb::Vec3s(0, 1, 0);
        }
        pa.setValue(openvdb::Coord(i, j, k), float(d));
        na.setValue(openvdb::Coord(i, j, k), n);
      }
  TriangleMesh mesh;
  for (const Vec3& q : {Vec3{25.8, 25.8, 0.2}, Vec3{25.9, 25.7, 0.4}, Vec3{25.7, 25.9, 0.6}})
    mesh.vertices.push_back(q * voxel);
  mesh.triangles.push_back({0, 1, 2});
  const MeshDeviation d = measureMeshDeviation(mesh, *phi, normals.get());
  EXPECT_EQ(d.featureSamples, 4u);
  EXPECT_EQ(d.samples, 0u);
  EXPECT_EQ(d.max, 0.0);
  // Against the corner planes, the outer corner's the edge's radial plane: 0.3 sqrt 2 voxel
  // at the first vertex and at the centroid.
  EXPECT_NEAR(d.featureMax, std::hypot(0.3, 0.3) * voxel, 1e-6);
}
