// PLY, read here: OpenMesh 9 crashes or hangs on some malformed PLY headers (found by
// fuzz_ply) and trusts declared counts.
#include "nuoffset/mesh/read_ply.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <utility>
#include <vector>

#include "nuoffset/errors.h"
#include "nuoffset/mesh/mesh_parsing.h"

namespace nuoffset {

namespace {

/// The value of type T stored (in host byte order) at @a b.
template <class T>
double loadAs(const unsigned char* b) {
  T v;
  std::memcpy(&v, b, sizeof(T));
  return double(v);
}

enum Type { None, I8, U8, I16, U16, I32, U32, F32, F64 };

Type typeOf(const std::string& t) {
  static const std::pair<const char*, Type> types[] = {
      {"char", I8},   {"uchar", U8},   {"short", I16},   {"ushort", U16},
      {"int", I32},   {"uint", U32},   {"float", F32},   {"double", F64},
      {"int8", I8},   {"uint8", U8},   {"int16", I16},   {"uint16", U16},
      {"int32", I32}, {"uint32", U32}, {"float32", F32}, {"float64", F64}};
  for (const auto& [n, ty] : types)
    if (t == n) return ty;
  return None;
}

int sizeOf(Type t) {
  return t == I8 || t == U8 ? 1 : t == I16 || t == U16 ? 2 : t == F64 ? 8 : 4;
}

struct Property {
  std::string name;
  Type type = None, countType = None;  // countType != None: a list
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> props;
};

/// One PLY file: header, then the elements' data in declaration order.
class PlyReader {
 public:
  PlyReader(const std::string& path, uintmax_t size)
      : path_(path), size_(size), in_(path, std::ios::binary) {}

  TriangleMesh read() {
    readHeader();
    findVertexAndFace();
    checkDeclaredCounts();
    return readData();
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw BadInput(path_ + ": malformed PLY: " + what);
  }

  /// The header (within the first 64 KiB): format, elements and their properties.
  void readHeader() {
    std::string head(size_t(std::min<uintmax_t>(size_, 65536)), '\0');
    in_.read(head.data(), std::streamsize(head.size()));
    const size_t endPos = head.find("end_header");
    if (endPos == std::string::npos) fail("no 'end_header' within the first 64 KB");
    for (size_t k = 0; k < endPos; ++k) {
      const unsigned char c = static_cast<unsigned char>(head[k]);
      if (c < 32 && c != '\n' && c != '\r' && c != '\t') fail("control characters in the header");
    }
    dataStart_ = head.find('\n', endPos);
    if (dataStart_ == std::string::npos) fail("no line end after 'end_header'");
    ++dataStart_;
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
      if (w == "format")
        readFormat(t);
      else if (w == "element")
        readElement(t, line);
      else if (w == "property")
        readProperty(t, line);
      else
        fail("unexpected header line '" + line.substr(0, 60) + "'");
    }
    if (format_.empty()) fail("no 'format' line");
  }

  void readFormat(std::istringstream& t) {
    std::string version;
    t >> format_ >> version;
    if (format_ != "ascii" && format_ != "binary_little_endian" && format_ != "binary_big_endian")
      fail("unknown format '" + format_.substr(0, 30) + "'");
    if (version != "1.0") fail("unknown version '" + version.substr(0, 30) + "'");
  }

  void readElement(std::istringstream& t, const std::string& line) {
    Element e;
    long double count = -1;
    if (!(t >> e.name >> count) || count < 0 || count > 2e9 || count != std::floor(count))
      fail("bad element line '" + line.substr(0, 60) + "'");
    e.count = uint64_t(count);
    elements_.push_back(e);
  }

  void readProperty(std::istringstream& t, const std::string& line) {
    if (elements_.empty()) fail("property before any element");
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
    elements_.back().props.push_back(p);
  }

  /// The vertex element with its x, y, z and the face element with its index list.
  void findVertexAndFace() {
    for (const Element& e : elements_) {
      if (e.name == "vertex") vertex_ = &e;
      if (e.name == "face") face_ = &e;
    }
    if (vertex_)
      for (size_t k = 0; k < vertex_->props.size(); ++k) {
        const Property& p = vertex_->props[k];
        if (p.countType != None) continue;
        if (p.name == "x") vx_ = int(k);
        if (p.name == "y") vy_ = int(k);
        if (p.name == "z") vz_ = int(k);
      }
    if (!vertex_ || vx_ < 0 || vy_ < 0 || vz_ < 0) fail("no 'element vertex' with x, y and z");
    if (face_)
      for (size_t k = 0; k < face_->props.size() && faceList_ < 0; ++k)
        if (face_->props[k].countType != None) faceList_ = int(k);
    if (!face_ || faceList_ < 0) fail("no 'element face' with a list of vertex indices");
  }

  /// Every element needs at least one byte (binary) or one line (ASCII): counts beyond the
  /// file are refused before anything is allocated.
  void checkDeclaredCounts() const {
    uint64_t declared = 0;
    for (const Element& e : elements_) declared += e.count;
    if (declared > size_ - dataStart_)
      fail("the header declares " + std::to_string(vertex_->count) + " vertices and " +
           std::to_string(face_->count) + " faces, more than the file's " + std::to_string(size_) +
           " bytes can hold");
  }

  std::string truncated(const char* what) const {
    return std::string(what) + std::to_string(vertex_->count) + " vertices and " +
           std::to_string(face_->count) + " faces (truncated?)";
  }

  /// The next value, of type @a t in the binary formats.
  double readValue(Type t) {
    if (ascii_) {
      if (!(in_ >> tok_)) fail(truncated("the file ends before the declared "));
      char* end = nullptr;
      const double v = std::strtod(tok_.c_str(), &end);
      if (end != tok_.c_str() + tok_.size()) fail("'" + tok_.substr(0, 30) + "' is not a number");
      return v;
    }
    unsigned char b[8];
    const int n = sizeOf(t);
    if (!in_.read(reinterpret_cast<char*>(b), n))
      fail(truncated("the binary data ends before the declared "));
    if (swap_) std::reverse(b, b + n);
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
  }

  /// One list property of element @a e; the face's index list (@a indices) becomes a fan.
  void readList(const Property& p, bool indices, TriangleMesh& m) {
    const double n = readValue(p.countType);
    if (n < 0 || n > 1e6 || n != std::floor(n)) fail("bad list length");
    if (indices) idx_.clear();
    for (int q = 0; q < int(n); ++q) {
      const double x = readValue(p.type);
      if (!indices) continue;
      if (x < 0 || x >= double(vertex_->count) || x != std::floor(x))
        fail("face index " + std::to_string(x) + " is out of range (" +
             std::to_string(vertex_->count) + " vertices)");
      idx_.push_back(uint32_t(x));
    }
    if (!indices) return;
    if (idx_.size() < 3) fail("a face needs at least 3 vertices");
    detail::addFan(m, idx_);
  }

  /// Every element's rows; vertices and faces are kept.
  TriangleMesh readData() {
    in_.clear();
    in_.seekg(std::streamoff(dataStart_));
    ascii_ = format_ == "ascii";
    swap_ = format_ == "binary_big_endian";
    TriangleMesh m;
    m.vertices.reserve(size_t(std::min<uint64_t>(vertex_->count, 1 << 22)));
    for (const Element& e : elements_) {
      for (uint64_t r = 0; r < e.count; ++r) {
        Vec3 v;
        for (size_t k = 0; k < e.props.size(); ++k) {
          const Property& p = e.props[k];
          if (p.countType != None) {
            readList(p, &e == face_ && int(k) == faceList_, m);
            continue;
          }
          const double x = readValue(p.type);
          if (&e != vertex_) continue;
          if (int(k) == vx_)
            v.x = x;
          else if (int(k) == vy_)
            v.y = x;
          else if (int(k) == vz_)
            v.z = x;
        }
        if (&e == vertex_) m.vertices.push_back(v);
      }
    }
    if (ascii_ && in_ >> tok_) fail("more data than the header declares");
    if (m.vertices.size() != vertex_->count) fail("vertex count mismatch");
    return m;
  }

  const std::string& path_;
  const uintmax_t size_;
  std::ifstream in_;
  std::string format_;
  size_t dataStart_ = 0;
  std::vector<Element> elements_;
  const Element *vertex_ = nullptr, *face_ = nullptr;
  int vx_ = -1, vy_ = -1, vz_ = -1, faceList_ = -1;
  bool ascii_ = false, swap_ = false;
  std::string tok_;
  std::vector<uint32_t> idx_;
};

}  // namespace

TriangleMesh readPly(const std::string& path, uintmax_t size) {
  return PlyReader(path, size).read();
}

}  // namespace nuoffset
