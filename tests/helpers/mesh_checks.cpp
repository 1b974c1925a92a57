#include "helpers/mesh_checks.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
#include <vector>

#include <gtest/gtest.h>

#include "nuoffset/errors.h"

#ifndef NUOFFSET_SOURCE_DIR
#define NUOFFSET_SOURCE_DIR "."
#endif
#ifndef NUOFFSET_TEST_SCRATCH
#define NUOFFSET_TEST_SCRATCH "/tmp/nuoffset_tests"
#endif

namespace checks {

std::string watertightOutward(const nuoffset::TriangleMesh& mesh, size_t shells) {
  const auto topo = nuoffset::analyzeTopology(mesh);
  std::ostringstream os;
  if (mesh.triangles.empty()) os << "empty mesh; ";
  if (topo.boundaryEdges) os << topo.boundaryEdges << " boundary edges; ";
  if (topo.nonManifoldEdges) os << topo.nonManifoldEdges << " non-manifold edges; ";
  if (topo.misorientedEdges) os << topo.misorientedEdges << " misoriented edges; ";
  if (shells && topo.components != shells)
    os << topo.components << " shells, expected " << shells << "; ";
  const double v = mesh.signedVolume();
  if (!(v > 0)) os << "signed volume " << v << " not positive; ";
  return os.str();
}

std::string stlSlicerDefects(const std::string& path, size_t* triangleCount, bool countZeroArea) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "cannot open " + path;
  char header[80];
  uint32_t n = 0;
  in.read(header, 80);
  in.read(reinterpret_cast<char*>(&n), 4);
  if (!in) return "truncated header";
  std::map<std::array<float, 3>, uint32_t> index;
  std::vector<std::array<float, 3>> pos;
  std::vector<std::array<uint32_t, 3>> tris(n);
  for (uint32_t t = 0; t < n; ++t) {
    char rec[50];
    in.read(rec, 50);
    if (!in) return "truncated at triangle " + std::to_string(t);
    for (int k = 0; k < 3; ++k) {
      std::array<float, 3> p;
      std::memcpy(p.data(), rec + 12 + 12 * k, 12);
      auto it = index.emplace(p, uint32_t(pos.size())).first;
      if (it->second == pos.size()) pos.push_back(p);
      tris[t][k] = it->second;
    }
  }
  if (triangleCount) *triangleCount = n;
  std::ostringstream os;
  // Edges: directed uses per undirected edge.
  std::map<std::pair<uint32_t, uint32_t>, std::pair<int, int>> edges;  // (a<b) -> (a->b, b->a)
  size_t zeroArea = 0, repeated = 0;
  double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  for (const auto& p : pos)
    for (int i = 0; i < 3; ++i)
      lo[i] = std::min(lo[i], double(p[i])), hi[i] = std::max(hi[i], double(p[i]));
  const double diag2 = (hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                       (hi[2] - lo[2]) * (hi[2] - lo[2]);
  for (const auto& t : tris) {
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) ++repeated;
    double u[3], v[3];
    for (int i = 0; i < 3; ++i)
      u[i] = double(pos[t[1]][i]) - pos[t[0]][i], v[i] = double(pos[t[2]][i]) - pos[t[0]][i];
    const double c[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                         u[0] * v[1] - u[1] * v[0]};
    if (!(std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]) > 1e-12 * diag2)) ++zeroArea;
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = t[k], b = t[(k + 1) % 3];
      if (a == b) continue;
      auto& e = edges[{std::min(a, b), std::max(a, b)}];
      (a < b ? e.first : e.second)++;
    }
  }
  size_t boundary = 0, nonManifold = 0, misoriented = 0;
  for (const auto& [k, e] : edges) {
    const int uses = e.first + e.second;
    if (uses == 1)
      ++boundary;
    else if (uses > 2)
      ++nonManifold;
    else if (e.first != 1)
      ++misoriented;
  }
  // Fans: around each vertex, triangles joined when they share an edge at the vertex.
  std::vector<std::vector<uint32_t>> around(pos.size());
  for (uint32_t t = 0; t < tris.size(); ++t)
    for (uint32_t v : std::set<uint32_t>(tris[t].begin(), tris[t].end())) around[v].push_back(t);
  size_t pinched = 0;
  for (uint32_t v = 0; v < pos.size(); ++v) {
    const auto& ts = around[v];
    std::vector<size_t> parent(ts.size());
    std::iota(parent.begin(), parent.end(), size_t(0));
    auto find = [&](size_t x) {
      while (parent[x] != x) x = parent[x];
      return x;
    };
    std::map<uint32_t, std::vector<size_t>> byNeighbour;
    for (size_t i = 0; i < ts.size(); ++i)
      for (uint32_t w : tris[ts[i]])
        if (w != v) byNeighbour[w].push_back(i);
    for (const auto& [w, list] : byNeighbour)
      if (list.size() == 2) parent[find(list[0])] = find(list[1]);
    size_t fans = 0;
    for (size_t i = 0; i < ts.size(); ++i) fans += find(i) == i;
    pinched += fans > 1;
  }
  if (boundary) os << boundary << " boundary edges; ";
  if (nonManifold) os << nonManifold << " non-manifold edges; ";
  if (misoriented) os << misoriented << " misoriented edges; ";
  if (pinched) os << pinched << " non-manifold vertices; ";
  if (zeroArea && countZeroArea)
    os << zeroArea << " zero-area triangles (" << repeated << " with a repeated vertex); ";
  return os.str();
}

void appendMesh(nuoffset::TriangleMesh& mesh, const nuoffset::TriangleMesh& piece) {
  const uint32_t base = uint32_t(mesh.vertices.size());
  mesh.vertices.insert(mesh.vertices.end(), piece.vertices.begin(), piece.vertices.end());
  for (const auto& t : piece.triangles)
    mesh.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

std::string scratchDir(const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path p = fs::path(NUOFFSET_TEST_SCRATCH) / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

std::string sharedModels() {
  namespace fs = std::filesystem;
  const fs::path p = fs::path(NUOFFSET_SOURCE_DIR) / ".." / "shared" / "models";
  return fs::is_directory(p) ? fs::canonical(p).string() : std::string();
}

std::string refusal(const std::function<void()>& write, const std::string& what) {
  try {
    write();
  } catch (const nuoffset::DefectiveOutput& e) {
    return e.what();
  }
  ADD_FAILURE() << what << " was written";
  return "";
}

}  // namespace checks
