// STL: binary read here (bounded by the file's size), ASCII checked here and parsed by
// OpenMesh.
#include "nuoffset/mesh/read_stl.h"

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/IO/importer/ImporterT.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include "nuoffset/errors.h"

namespace nuoffset {

namespace {

using OmMesh = OpenMesh::PolyMesh_ArrayKernelT<>;

/// An OpenMesh importer that records the polygon soup as the reader delivers it, before
/// OpenMesh's half-edge structure could drop non-manifold faces. Vertices are still passed on
/// to the (otherwise unused) OpenMesh mesh so that the handles readers use stay valid.
class SoupImporter : public OpenMesh::IO::ImporterT<OmMesh> {
 public:
  SoupImporter(OmMesh& m, TriangleMesh& out) : ImporterT<OmMesh>(m), out_(out) {}

  OpenMesh::VertexHandle add_vertex(const OpenMesh::Vec3f& p) override {
    out_.vertices.push_back({p[0], p[1], p[2]});
    return ImporterT<OmMesh>::add_vertex(p);
  }
  OpenMesh::VertexHandle add_vertex(const OpenMesh::Vec3d& p) override {
    out_.vertices.push_back({p[0], p[1], p[2]});
    return ImporterT<OmMesh>::add_vertex(OpenMesh::Vec3f(p));
  }
  // The PLY reader adds vertices first and sets their points afterwards.
  OpenMesh::VertexHandle add_vertex() override {
    out_.vertices.push_back({});
    return ImporterT<OmMesh>::add_vertex();
  }
  void set_point(OpenMesh::VertexHandle vh, const OpenMesh::Vec3f& p) override {
    if (vh.is_valid() && size_t(vh.idx()) < out_.vertices.size())
      out_.vertices[vh.idx()] = {p[0], p[1], p[2]};
    ImporterT<OmMesh>::set_point(vh, p);
  }
  OpenMesh::FaceHandle add_face(const VHandles& idx) override {
    if (idx.size() < 3) {
      ++badFaces;
      return OpenMesh::FaceHandle();
    }
    for (const auto& h : idx)
      if (!h.is_valid() || size_t(h.idx()) >= out_.vertices.size()) {
        ++badFaces;
        return OpenMesh::FaceHandle();
      }
    for (size_t i = 1; i + 1 < idx.size(); ++i)
      out_.triangles.push_back(
          {uint32_t(idx[0].idx()), uint32_t(idx[i].idx()), uint32_t(idx[i + 1].idx())});
    return OpenMesh::FaceHandle();  // the OpenMesh mesh is not built; readers treat an invalid
                                    // handle as "skipped"
  }
  size_t badFaces = 0;

 private:
  TriangleMesh& out_;
};

/// Decide binary vs ASCII STL from the file's content. Returns true for binary.
bool stlIsBinary(const std::string& path, uintmax_t size) {
  std::ifstream in(path, std::ios::binary);
  char header[84] = {};
  in.read(header, 84);
  const auto got = in.gcount();
  if (got >= 84) {
    uint32_t n = 0;
    std::memcpy(&n, header + 80, 4);
    if (uintmax_t(84) + uintmax_t(50) * n == size) return true;
  }
  std::string head(header, size_t(got));
  size_t i = 0;
  while (i < head.size() && std::isspace(static_cast<unsigned char>(head[i]))) ++i;
  if (head.compare(i, 5, "solid") == 0) return false;
  if (got >= 84) {
    uint32_t n = 0;
    std::memcpy(&n, header + 80, 4);
    std::ostringstream os;
    os << path << ": not a valid STL file: binary header claims " << n << " triangles ("
       << 84 + 50ull * n << " bytes) but the file has " << size
       << " bytes, and it does not start with 'solid' (truncated or corrupt)";
    throw BadInput(os.str());
  }
  throw BadInput(path +
                 ": not a valid STL file (too short for a binary STL and no 'solid' header)");
}

/// ASCII STL must close every facet; OpenMesh's reader is lenient about missing keywords, so
/// check the keyword structure first (cheap, one pass).
void checkAsciiStlStructure(const std::string& path) {
  std::ifstream in(path);
  std::string tok;
  long facets = 0, vertices = 0;
  enum { Top, InSolid, InFacet, InLoop } state = Top;
  auto fail = [&](const std::string& what) {
    std::ostringstream os;
    os << path << ": malformed ASCII STL near facet " << facets << ": " << what;
    throw BadInput(os.str());
  };
  int loopVerts = 0;
  while (in >> tok) {
    if (state == Top) {
      if (tok != "solid") fail("expected 'solid'");
      state = InSolid;
      std::string rest;
      std::getline(in, rest);  // solid name
      continue;
    }
    if (state == InSolid) {
      if (tok == "facet") {
        state = InFacet;
        ++facets;
        std::string rest;
        std::getline(in, rest);  // normal nx ny nz
      } else if (tok == "endsolid") {
        std::string rest;
        std::getline(in, rest);
        state = Top;
      } else {
        fail("expected 'facet' or 'endsolid', got '" + tok.substr(0, 40) + "'");
      }
    } else if (state == InFacet) {
      if (tok == "outer") {
        in >> tok;
        if (tok != "loop") fail("expected 'outer loop'");
        state = InLoop;
        loopVerts = 0;
      } else if (tok == "endfacet") {
        state = InSolid;
      } else {
        fail("expected 'outer loop' or 'endfacet', got '" + tok.substr(0, 40) + "'");
      }
    } else {  // InLoop
      if (tok == "vertex") {
        double x, y, z;
        if (!(in >> x >> y >> z)) {
          // NaN/Inf are refused later with a clearer message; other garbage here.
          fail("vertex coordinates are not numbers");
        }
        ++loopVerts;
        ++vertices;
      } else if (tok == "endloop") {
        if (loopVerts != 3)
          fail("a facet must have exactly 3 vertices, found " + std::to_string(loopVerts));
        state = InFacet;
      } else {
        fail("expected 'vertex' or 'endloop', got '" + tok.substr(0, 40) + "'");
      }
    }
  }
  if (state == InFacet || state == InLoop)
    fail("file ends inside a facet (missing 'endloop'/'endfacet')");
  if (state == InSolid && facets == 0) fail("file ends before 'endsolid'");
  if (facets == 0) throw BadInput(path + ": ASCII STL holds no facets");
}

/// Binary STL: read directly (trivial format, and we know the size is consistent).
TriangleMesh readBinaryStl(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  in.seekg(80);
  uint32_t n = 0;
  in.read(reinterpret_cast<char*>(&n), 4);
  TriangleMesh m;
  m.vertices.reserve(size_t(n) * 3);
  m.triangles.reserve(n);
  std::vector<char> buf(50 * 4096);
  uint32_t done = 0;
  while (done < n) {
    const uint32_t chunk = std::min<uint32_t>(4096, n - done);
    in.read(buf.data(), std::streamsize(chunk) * 50);
    if (in.gcount() != std::streamsize(chunk) * 50) throw BadInput(path + ": truncated binary STL");
    for (uint32_t i = 0; i < chunk; ++i) {
      const char* rec = buf.data() + size_t(i) * 50 + 12;  // skip the stored normal
      const uint32_t base = uint32_t(m.vertices.size());
      for (int k = 0; k < 3; ++k) {
        float p[3];
        std::memcpy(p, rec + 12 * k, 12);
        m.vertices.push_back({p[0], p[1], p[2]});
      }
      m.triangles.push_back({base, base + 1, base + 2});
    }
    done += chunk;
  }
  return m;
}

/// ASCII STL through OpenMesh's parser, recorded as a soup. \pre checkAsciiStlStructure.
TriangleMesh readAsciiStl(const std::string& path) {
  TriangleMesh mesh;
  OmMesh om;
  SoupImporter importer(om, mesh);
  OpenMesh::IO::Options opt;
  const bool ok = OpenMesh::IO::IOManager().read(path, importer, opt);
  if (!ok) throw BadInput(path + ": OpenMesh could not parse the file as stl");
  if (importer.badFaces > 0)
    throw BadInput(path + ": " + std::to_string(importer.badFaces) +
                   " faces reference missing vertices or have fewer than 3 corners");
  return mesh;
}

}  // namespace

TriangleMesh readStl(const std::string& path, uintmax_t size) {
  // Binary STL is read here, not by OpenMesh: OpenMesh 9 reports success with zero faces for
  // a truncated binary file, while this reader knows the size is consistent, allocates only
  // what the file holds, and keeps the raw triangle soup for validation.
  if (stlIsBinary(path, size)) {
    TriangleMesh mesh = readBinaryStl(path);
    if (!mesh.triangles.empty()) return mesh;
  } else {
    checkAsciiStlStructure(path);
  }
  return readAsciiStl(path);
}

}  // namespace nuoffset
