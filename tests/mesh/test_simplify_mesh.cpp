// Error-bounded simplification (mesh/simplify_mesh.h) against what the result must be:
// analytic shapes (a gridded box's faces, a sphere's radius), the input's own vertices, and
// the topology invariants (closed, manifold, outward; boundaries and pinches kept).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "helpers/mesh_checks.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/mesh/repair_mesh.h"
#include "nuoffset/mesh/simplify_mesh.h"

namespace {

using namespace nuoffset;

/// The unit cube [0, 1]^3 + @a offset with an n x n grid of squares on each face, vertices
/// shared along edges, outward.
TriangleMesh griddedCube(int n, const Vec3& offset = {}) {
  TriangleMesh m;
  std::map<std::array<int, 3>, uint32_t> index;
  auto vertex = [&](int i, int j, int k) {
    auto [it, added] = index.try_emplace({i, j, k}, uint32_t(m.vertices.size()));
    if (added) m.vertices.push_back(Vec3{double(i) / n, double(j) / n, double(k) / n} + offset);
    return it->second;
  };
  // Face (axis, side): the grid over the other two axes, wound outward.
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side)
      for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b) {
          auto at = [&](int u, int v) {
            std::array<int, 3> c{};
            c[axis] = side * n, c[(axis + 1) % 3] = u, c[(axis + 2) % 3] = v;
            return vertex(c[0], c[1], c[2]);
          };
          const uint32_t p = at(a, b), q = at(a + 1, b), r = at(a + 1, b + 1), s = at(a, b + 1);
          if (side == 1) {
            m.triangles.push_back({p, q, r});
            m.triangles.push_back({p, r, s});
          } else {
            m.triangles.push_back({p, r, q});
            m.triangles.push_back({p, s, r});
          }
        }
  return m;
}

/// Every vertex of @a out is the vertex of @a in that @a source names, bit for bit.
void expectVerticesKept(const TriangleMesh& in, const TriangleMesh& out,
                        const std::vector<uint32_t>& source) {
  ASSERT_EQ(source.size(), out.vertices.size());
  for (size_t v = 0; v < out.vertices.size(); ++v) {
    ASSERT_LT(source[v], in.vertices.size());
    EXPECT_EQ(out.vertices[v].x, in.vertices[source[v]].x);
    EXPECT_EQ(out.vertices[v].y, in.vertices[source[v]].y);
    EXPECT_EQ(out.vertices[v].z, in.vertices[source[v]].z);
  }
}

TEST(SimplifyMesh, AGriddedBoxBecomesItsFacesWithTheSameVolume) {
  const TriangleMesh in = griddedCube(24);
  ASSERT_EQ(checks::watertightOutward(in), "");
  SimplifyOptions o;
  o.maxError = 1e-3;
  SimplifyStats st;
  std::vector<uint32_t> source;
  const TriangleMesh out = simplifyMesh(in, {}, o, &st, &source);
  std::printf("gridded box: %zu -> %zu triangles, %zu collapses in %d passes\n",
              in.triangles.size(), out.triangles.size(), st.collapses, st.passes);
  EXPECT_EQ(checks::watertightOutward(out), "");
  EXPECT_EQ(findDefects(out, true).describe(), "no defects");
  expectVerticesKept(in, out, source);
  // Flat faces and straight edges: nothing but the cube is left to describe, exactly.
  EXPECT_NEAR(out.signedVolume(), 1.0, 1e-12);
  EXPECT_NEAR(out.area(), 6.0, 1e-12);
  EXPECT_LE(out.triangles.size(), in.triangles.size() / 50);
  EXPECT_EQ(in.vertices.size() - out.vertices.size(), st.collapses);
  // Each corner stays (three faces meet there: any collapse would leave the planes).
  for (const Vec3& c : makeBox({0.5, 0.5, 0.5}, {1, 1, 1}).vertices)
    EXPECT_TRUE(std::any_of(out.vertices.begin(), out.vertices.end(),
                            [&](const Vec3& v) { return length(v - c) < 1e-12; }))
        << c.x << " " << c.y << " " << c.z;
}

TEST(SimplifyMesh, ASphereStaysWithinItsErrorBudget) {
  // Every point of the result (a lattice on each triangle) within the budget of the sphere,
  // less the input's own chord error, which is the triangles' starting error.
  const double radius = 1.0, budget = 0.01;
  const TriangleMesh in = makeSphere({0, 0, 0}, radius, 6);
  auto farthest = [&](const TriangleMesh& m) {
    double worst = 0;
    for (const auto& t : m.triangles) {
      const Vec3 &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
      for (int u = 0; u <= 8; ++u)
        for (int v = 0; u + v <= 8; ++v)
          worst = std::max(
              worst, std::fabs(length(a + (b - a) * (u / 8.0) + (c - a) * (v / 8.0)) - radius));
    }
    return worst;
  };
  const double chord = farthest(in);
  ASSERT_LT(chord, budget / 4);
  SimplifyOptions o;
  o.maxError = budget;
  SimplifyStats st;
  const TriangleMesh out =
      simplifyMesh(in, std::vector<float>(in.triangles.size(), float(chord)), o, &st);
  const double worst = farthest(out);
  std::printf("sphere: %zu -> %zu triangles, farthest point %.5f (input %.5f, budget %.3f)\n",
              in.triangles.size(), out.triangles.size(), worst, chord, budget);
  EXPECT_EQ(checks::watertightOutward(out), "");
  EXPECT_EQ(findDefects(out, true).describe(), "no defects");
  EXPECT_LE(worst, budget);
  EXPECT_LT(out.triangles.size(), in.triangles.size() / 4);
}

TEST(SimplifyMesh, SpentBudgetsFrozenVerticesAndBoundariesStay) {
  const TriangleMesh cube = griddedCube(8);
  SimplifyOptions o;
  o.maxError = 1e-3;
  // Budgets spent already: nothing moves.
  const TriangleMesh same = simplifyMesh(cube, std::vector<float>(cube.triangles.size(), 1e-3f), o);
  EXPECT_EQ(same.triangles, cube.triangles);

  // Frozen vertices are neither removed nor taken onto.
  std::vector<uint8_t> frozen(cube.vertices.size(), 0);
  for (size_t v = 0; v < frozen.size(); v += 3) frozen[v] = 1;
  o.frozen = &frozen;
  std::vector<uint32_t> source;
  const TriangleMesh some = simplifyMesh(cube, {}, o, nullptr, &source);
  EXPECT_EQ(checks::watertightOutward(some), "");
  std::set<uint32_t> kept(source.begin(), source.end());
  for (uint32_t v = 0; v < frozen.size(); ++v) {
    if (frozen[v]) {
      EXPECT_TRUE(kept.count(v)) << v;
    }
  }
  EXPECT_LT(some.triangles.size(), cube.triangles.size());
  o.frozen = nullptr;

  // An open mesh (the cube without its top face, as a tile's cut leaves it): every boundary
  // vertex stays and the boundary is the same loop of edges.
  TriangleMesh open = cube;
  open.triangles.erase(std::remove_if(open.triangles.begin(), open.triangles.end(),
                                      [&](const auto& t) {
                                        return open.vertices[t[0]].z == 1 &&
                                               open.vertices[t[1]].z == 1 &&
                                               open.vertices[t[2]].z == 1;
                                      }),
                       open.triangles.end());
  const TriangleMesh cut = simplifyMesh(open, {}, o, nullptr, &source);
  auto boundary = [](const TriangleMesh& m, const std::vector<uint32_t>* map) {
    std::map<std::pair<uint32_t, uint32_t>, int> uses;
    for (const auto& t : m.triangles)
      for (int k = 0; k < 3; ++k) {
        uint32_t a = t[k], b = t[(k + 1) % 3];
        if (map) a = (*map)[a], b = (*map)[b];
        ++uses[{std::min(a, b), std::max(a, b)}];
      }
    std::set<std::pair<uint32_t, uint32_t>> edges;
    for (const auto& [e, n] : uses)
      if (n == 1) edges.insert(e);
    return edges;
  };
  EXPECT_EQ(boundary(cut, &source), boundary(open, nullptr));
  EXPECT_EQ(analyzeTopology(cut).boundaryEdges, 4u * 8u);
  EXPECT_LT(cut.triangles.size(), open.triangles.size() / 4);
}

TEST(SimplifyMesh, APinchedVertexIsLeftForTheRepair) {
  // Two cubes sharing one corner: that vertex has two fans, and stays as it is (repairMesh
  // splits it); the rest simplifies.
  TriangleMesh m = griddedCube(8);
  const TriangleMesh other = griddedCube(8, {1, 1, 1});
  checks::appendMesh(m, other);
  weldExactDuplicates(m);
  ASSERT_EQ(findDefects(m, false).nonManifoldVertices, 1u);
  SimplifyOptions o;
  o.maxError = 1e-3;
  const TriangleMesh out = simplifyMesh(m, {}, o);
  const MeshDefects d = findDefects(out, false);
  EXPECT_EQ(d.nonManifoldVertices, 1u);
  EXPECT_EQ(d.boundaryEdges + d.nonManifoldEdges + d.misorientedEdges + d.zeroAreaTriangles, 0u);
  EXPECT_NEAR(out.signedVolume(), 2.0, 1e-12);
  EXPECT_LT(out.triangles.size(), m.triangles.size() / 10);
}

}  // namespace
