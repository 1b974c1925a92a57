#include "nuoffset/mesh/write_stl.h"

#include <cstring>
#include <fstream>
#include <vector>

#include "nuoffset/atomic_file.h"
#include "nuoffset/detail/stl_record.h"
#include "nuoffset/errors.h"

namespace nuoffset {

void writeStl(const TriangleMesh& mesh, const std::string& path, double scale,
              const std::string& header) {
  writeAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError(path + ": cannot create output file");
    char head[80];
    detail::stlHeader(header, head);
    out.write(head, 80);
    const uint32_t n = uint32_t(mesh.triangles.size());
    out.write(reinterpret_cast<const char*>(&n), 4);
    std::vector<char> buf;
    buf.reserve(50 * 4096);
    for (size_t i = 0; i < mesh.triangles.size(); ++i) {
      const auto& t = mesh.triangles[i];
      const size_t off = buf.size();
      buf.resize(off + 50);
      detail::stlRecord(mesh.vertices[t[0]] * scale, mesh.vertices[t[1]] * scale,
                        mesh.vertices[t[2]] * scale, buf.data() + off);
      if (buf.size() >= 50 * 4096) {
        out.write(buf.data(), std::streamsize(buf.size()));
        buf.clear();
      }
    }
    out.write(buf.data(), std::streamsize(buf.size()));
    out.close();
    if (!out) throw IoError(path + ": write failed (disk full?)");
  });
}

MeshRepair writeValidStl(const TriangleMesh& mesh, const std::string& path, double scale,
                         const std::string& header, double separation, bool countSelfIntersections,
                         const ThreeMfInfo* threeMf) {
  TriangleMesh out = roundedAsWritten(mesh, scale);
  MeshRepair repair = repairMesh(out, separation, countSelfIntersections);
  if (repair.before.repairable()) {
    out = roundedAsWritten(out, 1.0);
    repair.after = findDefects(out, countSelfIntersections);
  }
  requireWritable(repair, path);
  if (threeMf)
    write3mf(out, path, 1.0, *threeMf);
  else
    writeStl(out, path, 1.0, header);
  repair.writtenTriangles = out.triangles.size();
  return repair;
}

}  // namespace nuoffset
