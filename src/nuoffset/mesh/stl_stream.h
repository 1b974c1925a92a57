/// @file stl_stream.h
/// @brief A valid binary STL written piece by piece (tile by tile), never held whole.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "nuoffset/geometry.h"
#include "nuoffset/mesh/repair_mesh.h"
#include "nuoffset/mesh/triangle_mesh.h"

namespace nuoffset {

/// Writes what writeValidStl writes for the union of the pieces it is given, holding only a
/// window: the triangles near where pieces are still to come.
///
/// Each piece is rounded as the file stores it and welded onto the window. A vertex farther
/// than Options::margin from every box still pending has all its triangles: it settles, is
/// examined and repaired once (findWindowDefects, repairWindow), and every triangle whose
/// vertices have all settled is written and leaves the window. Self-intersections are
/// counted among the window's triangles, pairs with one being written, and refuse the file as
/// writeValidStl does (requireWritable). finish() writes the
/// rest, patches the triangle count into the header and renames the file over its path.
/// Until then the path is untouched; a stream destroyed unfinished removes its temporary.
class ValidStlStream {
 public:
  struct Options {
    double scale = 1;       ///< file units per piece unit
    std::string header;     ///< the STL header (80 bytes at most are kept)
    double separation = 0;  ///< repairMesh's sheet separation, file units
    /// findDefects' zero-area tolerance, file units^2: zeroAreaTolerance of the whole mesh's
    /// expected bounds, so that it does not depend on the pieces.
    double zeroAreaTolerance = 0;
    bool countSelfIntersections = true;
    /// Piece units: no vertex of a later piece lies farther than this from the pending
    /// boxes given with the earlier pieces.
    double margin = 0;
    /// Piece units: a point near the whole mesh, the reference of signedVolume().
    Vec3 volumeOrigin;
  };

  /// \throw IoError when the temporary beside @a path cannot be created.
  ValidStlStream(const std::string& path, const Options& options);
  ~ValidStlStream();
  ValidStlStream(const ValidStlStream&) = delete;
  ValidStlStream& operator=(const ValidStlStream&) = delete;

  /// Add @a piece (piece units); @a pending (piece units) holds every later piece's
  /// triangles, each within Options::margin. Boxes may be unbounded along an axis.
  /// \throw IoError on a failed write; std::logic_error when a piece reaches a vertex that
  /// had settled (the pending boxes or the margin were wrong).
  void add(const TriangleMesh& piece, const std::vector<Box3>& pending);

  /// Write what is left and commit the file.
  /// \return the defects before the repair and those of the file, as writeValidStl.
  /// \throw MeshRefused naming the path and the defects left (nothing written); IoError.
  MeshRepair finish();

  size_t pieceTriangles() const;   ///< triangles of the pieces added so far (before repair)
  double signedVolume() const;     ///< of the pieces added so far, piece units^3
  size_t windowTriangles() const;  ///< triangles held now
  size_t largestWindow() const;    ///< most triangles held after any add()

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nuoffset
