// The bounded mesher's last phase (ExtractOptions::simplify) and the tiles' form of it:
// simplifyMesh within the bound, the result checked for crossings and measured, the region
// of a failed attempt frozen for the next.
#include "nuoffset/volume/simplify_within_bound.h"

#include <algorithm>
#include <cstdint>
#include <optional>
#include <vector>

#include "nuoffset/mesh/simplify_mesh.h"
#include "nuoffset/volume/extract.h"
#include "nuoffset/volume/kernel/feature_voxels.h"
#include "nuoffset/volume/kernel/mesh_crossings.h"

namespace nuoffset {
namespace {

/// The share of the bound the simplification may spend: its error figures are root mean
/// squares, not bounds, and what measures beyond the bound costs another attempt (the
/// armadillo at 2 in, 0.005 in, at the corner: 3 attempts at the whole bound, 2 at 0.8, for
/// 19% more triangles; the 12-part demo job: 0.35% of adaptivity 0's triangles, 0.40%).
constexpr double kSimplifyShare = 0.8;

/// Freeze every vertex of @a mesh's triangles whose bounding boxes meet those of
/// @a simple's triangles @a bad (their corners' indices in @a mesh: @a source): the region
/// where a simplification crossed or measured beyond stays as the mesher made it, on every
/// sheet there (freezing only the corners let the neighbours cross again).
void freezeAround(const TriangleMesh& mesh, const TriangleMesh& simple,
                  const std::vector<uint32_t>& bad, const std::vector<uint32_t>& source,
                  std::vector<uint8_t>& frozen) {
  TriangleMesh both = mesh;  // mesh's triangles, then the bad ones (on mesh's vertices)
  std::vector<uint32_t> seeds;
  for (uint32_t t : bad) {
    const auto& tri = simple.triangles[t];
    seeds.push_back(uint32_t(both.triangles.size()));
    both.triangles.push_back({source[tri[0]], source[tri[1]], source[tri[2]]});
  }
  for (uint32_t t : kernel::trianglesMeeting(both, seeds))
    for (uint32_t v : both.triangles[t]) frozen[v] = 1;
}

}  // namespace

void simplifyMeasured(TriangleMesh& mesh, const std::vector<float>& perTriangle,
                      const openvdb::FloatGrid& grid, const ExtractOptions& options,
                      const openvdb::BoolTree* nearFeatures, const openvdb::BoolTree* kinks,
                      std::optional<MeshDeviation>& deviation, SimplifyReport& r) {
  r.trianglesBefore = mesh.triangles.size();
  std::vector<uint8_t> frozen(mesh.vertices.size(), 0);
  if (!options.pinned.empty())
    for (size_t v = 0; v < mesh.vertices.size(); ++v)
      frozen[v] = insideAny(mesh.vertices[v], options.pinned);
  SimplifyOptions so;
  so.maxError = kSimplifyShare * options.maxDeviation;
  so.frozen = &frozen;
  std::vector<uint32_t> source;
  std::vector<float> beyond;
  // The mesher's mesh may measure beyond the bound where its refinement ran out (its
  // triangles there keep their error, and no collapse touches them): not worse than that.
  const double limit = std::max(options.maxDeviation, deviation ? deviation->max : 0.0);
  for (r.attempts = 1; r.attempts <= kMaxSimplifyAttempts; ++r.attempts) {
    SimplifyStats ss;
    TriangleMesh simple = simplifyMesh(mesh, perTriangle, so, &ss, &source);
    std::vector<uint32_t> bad = kernel::crossingTriangles(simple, options.writtenScale);
    if (bad.empty()) {
      const MeshDeviation d =
          measureMeshDeviation(simple, grid, options.normals, &beyond, nearFeatures, kinks);
      // In float, as perTriangle holds it: a limit that is a split mesh's maximum
      // (extractSurface) is a float, up to half a unit in the last place below the double
      // maximum of the same samples, which the unchanged triangles measure again (on
      // fertility at 0.004 in, every attempt failed on it).
      if (float(d.max) <= float(limit)) {
        mesh = std::move(simple);
        deviation = d;
        r.verticesRemoved = ss.collapses;
        r.kept = true;
        return;
      }
      for (size_t t = 0; t < beyond.size(); ++t)
        if (beyond[t] > limit) bad.push_back(uint32_t(t));
    }
    freezeAround(mesh, simple, bad, source, frozen);
  }
  r.attempts = kMaxSimplifyAttempts;
}

MeshDeviation simplifyWithinBound(TriangleMesh& mesh, const openvdb::FloatGrid& grid,
                                  const ExtractOptions& options, SimplifyReport& report) {
  openvdb::BoolTree::Ptr nearFeatures, kinks;
  if (options.normals) {
    nearFeatures = kernel::nearFeatureVoxels(*kernel::featureVoxels(*options.normals));
    kinks = kernel::kinkedVoxels(*options.normals);
  }
  std::vector<float> perTriangle;
  std::optional<MeshDeviation> deviation = measureMeshDeviation(
      mesh, grid, options.normals, &perTriangle, nearFeatures.get(), kinks.get());
  report = {};
  if (options.maxDeviation > 0 && !mesh.triangles.empty())
    simplifyMeasured(mesh, perTriangle, grid, options, nearFeatures.get(), kinks.get(), deviation,
                     report);
  return *deviation;
}

}  // namespace nuoffset
