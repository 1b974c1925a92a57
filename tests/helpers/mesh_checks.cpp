#include "helpers/mesh_checks.h"

#include <filesystem>
#include <sstream>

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

}  // namespace checks
