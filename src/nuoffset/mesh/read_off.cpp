// ASCII OFF, read here.
#include "nuoffset/mesh/read_off.h"

#include <algorithm>
#include <fstream>
#include <iterator>
#include <sstream>
#include <vector>

#include "nuoffset/errors.h"
#include "nuoffset/mesh/mesh_parsing.h"

namespace nuoffset {

using detail::addFan;
using detail::parseNumber;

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

}  // namespace nuoffset
