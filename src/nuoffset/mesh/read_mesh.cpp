#include "nuoffset/mesh/read_mesh.h"

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/IO/importer/ImporterT.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include "nuoffset/errors.h"

namespace nuoffset {

namespace fs = std::filesystem;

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

std::string lowerExt(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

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

/// The value of type T stored (in host byte order) at @a b.
template <class T>
double loadAs(const unsigned char* b) {
  T v;
  std::memcpy(&v, b, sizeof(T));
  return double(v);
}

/// PLY, read here (ASCII and binary, either byte order): OpenMesh 9 crashes or hangs on some
/// malformed PLY headers (found by fuzz_ply) and trusts declared counts. The vertex element
/// must have x, y, z; the face element's first list property holds the vertex indices;
/// every other element and property is read and skipped.
TriangleMesh readPly(const std::string& path, uintmax_t size) {
  std::ifstream in(path, std::ios::binary);
  std::string head(size_t(std::min<uintmax_t>(size, 65536)), '\0');
  in.read(head.data(), std::streamsize(head.size()));
  auto fail = [&](const std::string& what) { throw BadInput(path + ": malformed PLY: " + what); };
  const size_t endPos = head.find("end_header");
  if (endPos == std::string::npos) fail("no 'end_header' within the first 64 KB");
  for (size_t k = 0; k < endPos; ++k) {
    const unsigned char c = static_cast<unsigned char>(head[k]);
    if (c < 32 && c != '\n' && c != '\r' && c != '\t') fail("control characters in the header");
  }
  size_t dataStart = head.find('\n', endPos);
  if (dataStart == std::string::npos) fail("no line end after 'end_header'");
  ++dataStart;
  enum Type { None, I8, U8, I16, U16, I32, U32, F32, F64 };
  auto typeOf = [](const std::string& t) {
    static const std::pair<const char*, Type> types[] = {
        {"char", I8},   {"uchar", U8},   {"short", I16},   {"ushort", U16},
        {"int", I32},   {"uint", U32},   {"float", F32},   {"double", F64},
        {"int8", I8},   {"uint8", U8},   {"int16", I16},   {"uint16", U16},
        {"int32", I32}, {"uint32", U32}, {"float32", F32}, {"float64", F64}};
    for (const auto& [n, ty] : types)
      if (t == n) return ty;
    return None;
  };
  auto sizeOf = [](Type t) {
    return t == I8 || t == U8 ? 1 : t == I16 || t == U16 ? 2 : t == F64 ? 8 : 4;
  };
  struct Property {
    std::string name;
    Type type = None, countType = None;  // countType != None: a list
  };
  struct Element {
    std::string name;
    uint64_t count = 0;
    std::vector<Property> props;
  };
  std::vector<Element> elements;
  std::string format;
  std::istringstream lines(head.substr(0, endPos));
  std::string line;
  int lineNo = 0;
  while (std::getline(lines, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream t(line);
    std::string w;
    t >> w;
    if (++lineNo == 1) {
      if (w != "ply") fail("the first line must be 'ply'");
      continue;
    }
    if (w.empty() || w == "comment" || w == "obj_info") continue;
    if (w == "format") {
      std::string version;
      t >> format >> version;
      if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
        fail("unknown format '" + format.substr(0, 30) + "'");
      if (version != "1.0") fail("unknown version '" + version.substr(0, 30) + "'");
    } else if (w == "element") {
      Element e;
      long double count = -1;
      if (!(t >> e.name >> count) || count < 0 || count > 2e9 || count != std::floor(count))
        fail("bad element line '" + line.substr(0, 60) + "'");
      e.count = uint64_t(count);
      elements.push_back(e);
    } else if (w == "property") {
      if (elements.empty()) fail("property before any element");
      Property p;
      std::string type;
      t >> type;
      if (type == "list") {
        std::string ct, it;
        t >> ct >> it >> p.name;
        p.countType = typeOf(ct);
        p.type = typeOf(it);
        if (p.countType == None || p.type == None || p.name.empty() || p.countType == F32 ||
            p.countType == F64)
          fail("bad list property '" + line.substr(0, 60) + "'");
      } else {
        t >> p.name;
        p.type = typeOf(type);
        if (p.type == None || p.name.empty()) fail("bad property '" + line.substr(0, 60) + "'");
      }
      elements.back().props.push_back(p);
    } else {
      fail("unexpected header line '" + line.substr(0, 60) + "'");
    }
  }
  if (format.empty()) fail("no 'format' line");
  int vx = -1, vy = -1, vz = -1;
  const Element *vertex = nullptr, *face = nullptr;
  for (const Element& e : elements) {
    if (e.name == "vertex") vertex = &e;
    if (e.name == "face") face = &e;
  }
  if (vertex)
    for (size_t k = 0; k < vertex->props.size(); ++k) {
      const Property& p = vertex->props[k];
      if (p.countType != None) continue;
      if (p.name == "x") vx = int(k);
      if (p.name == "y") vy = int(k);
      if (p.name == "z") vz = int(k);
    }
  if (!vertex || vx < 0 || vy < 0 || vz < 0) fail("no 'element vertex' with x, y and z");
  int faceList = -1;
  if (face)
    for (size_t k = 0; k < face->props.size() && faceList < 0; ++k)
      if (face->props[k].countType != None) faceList = int(k);
  if (!face || faceList < 0) fail("no 'element face' with a list of vertex indices");
  // Every element needs at least one byte (binary) or one line (ASCII): counts beyond the
  // file are refused before anything is allocated.
  uint64_t declared = 0;
  for (const Element& e : elements) declared += e.count;
  if (declared > size - dataStart)
    fail("the header declares " + std::to_string(vertex->count) + " vertices and " +
         std::to_string(face->count) + " faces, more than the file's " + std::to_string(size) +
         " bytes can hold");

  in.clear();
  in.seekg(std::streamoff(dataStart));
  const bool ascii = format == "ascii";
  const bool swap = format == "binary_big_endian";
  std::string tok;
  auto readValue = [&](Type t) -> double {
    if (ascii) {
      if (!(in >> tok))
        fail("the file ends before the declared " + std::to_string(vertex->count) +
             " vertices and " + std::to_string(face->count) + " faces (truncated?)");
      char* end = nullptr;
      const double v = std::strtod(tok.c_str(), &end);
      if (end != tok.c_str() + tok.size()) fail("'" + tok.substr(0, 30) + "' is not a number");
      return v;
    }
    unsigned char b[8];
    const int n = sizeOf(t);
    if (!in.read(reinterpret_cast<char*>(b), n))
      fail("the binary data ends before the declared " + std::to_string(vertex->count) +
           " vertices and " + std::to_string(face->count) + " faces (truncated?)");
    if (swap) std::reverse(b, b + n);
    switch (t) {
      case I8:
        return double(int8_t(b[0]));
      case U8:
        return double(b[0]);
      case I16:
        return loadAs<int16_t>(b);
      case U16:
        return loadAs<uint16_t>(b);
      case I32:
        return loadAs<int32_t>(b);
      case U32:
        return loadAs<uint32_t>(b);
      case F32:
        return loadAs<float>(b);
      case F64:
        return loadAs<double>(b);
      default:
        return 0;
    }
  };
  TriangleMesh m;
  m.vertices.reserve(size_t(std::min<uint64_t>(vertex->count, 1 << 22)));
  std::vector<uint32_t> idx;
  for (const Element& e : elements) {
    for (uint64_t r = 0; r < e.count; ++r) {
      Vec3 v;
      for (size_t k = 0; k < e.props.size(); ++k) {
        const Property& p = e.props[k];
        if (p.countType == None) {
          const double x = readValue(p.type);
          if (&e == vertex) {
            if (int(k) == vx)
              v.x = x;
            else if (int(k) == vy)
              v.y = x;
            else if (int(k) == vz)
              v.z = x;
          }
          continue;
        }
        const double n = readValue(p.countType);
        if (n < 0 || n > 1e6 || n != std::floor(n)) fail("bad list length");
        const bool indices = &e == face && int(k) == faceList;
        if (indices) idx.clear();
        for (int q = 0; q < int(n); ++q) {
          const double x = readValue(p.type);
          if (!indices) continue;
          if (x < 0 || x >= double(vertex->count) || x != std::floor(x))
            fail("face index " + std::to_string(x) + " is out of range (" +
                 std::to_string(vertex->count) + " vertices)");
          idx.push_back(uint32_t(x));
        }
        if (indices) {
          if (idx.size() < 3) fail("a face needs at least 3 vertices");
          for (size_t q = 2; q < idx.size(); ++q)
            m.triangles.push_back({idx[0], idx[q - 1], idx[q]});
        }
      }
      if (&e == vertex) m.vertices.push_back(v);
    }
  }
  if (ascii && in >> tok) fail("more data than the header declares");
  if (m.vertices.size() != vertex->count) fail("vertex count mismatch");
  return m;
}

/// Add polygon @a idx (0-based) as a triangle fan.
void addFan(TriangleMesh& m, const std::vector<uint32_t>& idx) {
  for (size_t k = 2; k < idx.size(); ++k) m.triangles.push_back({idx[0], idx[k - 1], idx[k]});
}

double parseNumber(const std::string& tok, const std::function<void(const std::string&)>& fail) {
  char* end = nullptr;
  const double v = std::strtod(tok.c_str(), &end);
  if (tok.empty() || end != tok.c_str() + tok.size())
    fail("'" + tok.substr(0, 30) + "' is not a number");
  return v;  // NaN and Inf are refused by validation, with the count
}

/// OBJ, read here: OpenMesh 9's reader asserts on malformed face lines (found by fuzz_obj).
/// v x y z [w]; f a b c ... with a, a/t, a//n or a/t/n, 1-based or negative (relative);
/// polygons are fans; every other statement (vt, vn, g, o, s, usemtl, l, ...) is ignored.
TriangleMesh readObj(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  TriangleMesh m;
  std::string line;
  size_t lineNo = 0;
  auto fail = [&](const std::string& what) {
    throw BadInput(path + ": malformed OBJ at line " + std::to_string(lineNo) + ": " + what);
  };
  std::vector<uint32_t> idx;
  while (std::getline(in, line)) {
    ++lineNo;
    std::istringstream t(line);
    std::string w;
    if (!(t >> w) || w[0] == '#') continue;
    if (w == "v") {
      std::string a, b, c;
      if (!(t >> a >> b >> c)) fail("a vertex needs three coordinates");
      m.vertices.push_back({parseNumber(a, fail), parseNumber(b, fail), parseNumber(c, fail)});
    } else if (w == "f") {
      idx.clear();
      std::string tok;
      while (t >> tok) {
        const std::string first = tok.substr(0, tok.find('/'));
        char* end = nullptr;
        const long long v = std::strtoll(first.c_str(), &end, 10);
        if (first.empty() || end != first.c_str() + first.size())
          fail("face index '" + tok.substr(0, 30) + "' is not an integer");
        const long long n = (long long)m.vertices.size();
        const long long i = v > 0 ? v - 1 : n + v;
        if (v == 0) fail("face index 0 (OBJ indices start at 1)");
        if (i < 0 || i >= n)
          fail("face index " + std::to_string(v) + " is out of range (" + std::to_string(n) +
               " vertices so far)");
        idx.push_back(uint32_t(i));
      }
      if (idx.size() < 3) fail("a face needs at least 3 vertices");
      addFan(m, idx);
    }
  }
  return m;
}

/// ASCII OFF (and COFF / NOFF: extra numbers after x y z are ignored), read here; the
/// declared counts are checked against what the file holds.
TriangleMesh readOff(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  size_t lineNo = 0;
  auto fail = [&](const std::string& what) {
    throw BadInput(path + ": malformed OFF" +
                   (lineNo ? " at line " + std::to_string(lineNo) : std::string()) + ": " + what);
  };
  std::string line;
  auto next = [&]() -> bool {  // the next line that is not blank or a comment
    while (std::getline(in, line)) {
      ++lineNo;
      const size_t h = line.find('#');
      if (h != std::string::npos) line.resize(h);
      if (line.find_first_not_of(" \t\r") != std::string::npos) return true;
    }
    return false;
  };
  if (!next()) fail("empty header");
  std::istringstream head(line);
  std::string magic;
  head >> magic;
  if (magic.size() < 3 || magic.compare(magic.size() - 3, 3, "OFF") != 0)
    fail("the file must start with 'OFF'");
  if (magic.find('4') != std::string::npos || magic.find('n') != std::string::npos)
    fail("only 3D OFF is supported");
  std::string tok;
  if (head >> tok && tok == "BINARY")
    fail("binary OFF is not supported; use ASCII OFF, PLY or STL");
  std::istringstream counts;
  if (!tok.empty()) {
    counts.str(tok + " " + std::string(std::istreambuf_iterator<char>(head), {}));
  } else {
    if (!next()) fail("no vertex and face counts");
    counts.str(line);
  }
  long long nv = -1, nf = -1;
  if (!(counts >> nv >> nf) || nv < 0 || nf < 0) fail("bad vertex and face counts");
  if (nv > 2000000000LL || nf > 2000000000LL) fail("counts beyond 2e9");
  TriangleMesh m;
  m.vertices.reserve(size_t(std::min<long long>(nv, 1 << 20)));
  for (long long i = 0; i < nv; ++i) {
    if (!next())
      fail("the header declares " + std::to_string(nv) + " vertices but the file ends after " +
           std::to_string(i));
    std::istringstream t(line);
    std::string a, b, c;
    if (!(t >> a >> b >> c)) fail("a vertex needs three coordinates");
    m.vertices.push_back({parseNumber(a, fail), parseNumber(b, fail), parseNumber(c, fail)});
  }
  std::vector<uint32_t> idx;
  for (long long f = 0; f < nf; ++f) {
    if (!next())
      fail("the header declares " + std::to_string(nf) + " faces but the file ends after " +
           std::to_string(f));
    std::istringstream t(line);
    long long n = 0;
    if (!(t >> n) || n < 3 || n > 1000000) fail("a face needs a vertex count of at least 3");
    idx.clear();
    for (long long k = 0; k < n; ++k) {
      long long v;
      if (!(t >> v)) fail("a face lists fewer indices than its count");
      if (v < 0 || v >= nv)
        fail("face index " + std::to_string(v) + " is out of range (" + std::to_string(nv) +
             " vertices)");
      idx.push_back(uint32_t(v));
    }
    addFan(m, idx);
  }
  return m;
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

}  // namespace

TriangleMesh readMesh(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw BadInput(path + ": no such file");
  if (fs::is_directory(path, ec)) throw BadInput(path + ": is a directory, not a mesh file");
  const uintmax_t size = fs::file_size(path, ec);
  if (ec) throw BadInput(path + ": cannot read file size: " + ec.message());
  if (size == 0) throw BadInput(path + ": file is empty");
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw BadInput(path + ": cannot open for reading");
  }
  const std::string ext = lowerExt(path);
  TriangleMesh mesh;
  if (ext == ".stl") {
    if (stlIsBinary(path, size)) {
      // Binary STL is read here, not by OpenMesh: OpenMesh 9 reports success with zero faces
      // for a truncated binary file (checked), while this reader knows the size is consistent,
      // allocates only what the file holds, and keeps the raw triangle soup for validation.
      mesh = readBinaryStl(path);
    } else {
      checkAsciiStlStructure(path);
    }
  } else if (ext == ".ply") {
    mesh = readPly(path, size);
  } else if (ext == ".obj") {
    mesh = readObj(path);
  } else if (ext == ".off") {
    mesh = readOff(path);
  } else {
    throw BadInput(path + ": unsupported mesh format '" + ext + "' (use .stl, .obj, .ply or .off)");
  }
  if (mesh.triangles.empty() && ext == ".stl") {
    OmMesh om;
    SoupImporter importer(om, mesh);
    OpenMesh::IO::Options opt;
    const bool ok = OpenMesh::IO::IOManager().read(path, importer, opt);
    if (!ok) throw BadInput(path + ": OpenMesh could not parse the file as " + ext.substr(1));
    if (importer.badFaces > 0)
      throw BadInput(path + ": " + std::to_string(importer.badFaces) +
                     " faces reference missing vertices or have fewer than 3 corners");
  }
  if (mesh.triangles.empty()) throw BadInput(path + ": the file holds no triangles");
  weldExactDuplicates(mesh);
  return mesh;
}

}  // namespace nuoffset
