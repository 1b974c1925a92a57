// OBJ, read here: OpenMesh 9's reader asserts on malformed face lines (found by fuzz_obj).
#include "nuoffset/mesh/read_obj.h"

#include <fstream>
#include <sstream>
#include <vector>

#include "nuoffset/errors.h"
#include "nuoffset/mesh/mesh_parsing.h"

namespace nuoffset {

using detail::addFan;
using detail::parseNumber;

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

}  // namespace nuoffset
