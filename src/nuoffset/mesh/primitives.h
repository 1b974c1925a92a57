/// @file primitives.h
/// @brief Closed, outward-oriented meshes the project generates itself (tests, demo parts).
#pragma once

#include "nuoffset/mesh/triangle_mesh.h"

namespace nuoffset {

/// A box centred at @a centre with edge lengths @a size, rotated by @a rotateDegrees about
/// the vertical axis through its centre (counter-clockwise seen from above). 12 triangles.
TriangleMesh makeBox(const Vec3& centre, const Vec3& size, double rotateDegrees = 0);

/// A rectangular frame: a box of @a size with a vertical square through-hole of side
/// @a hole in the middle (genus 1). 32 triangles.
TriangleMesh makeFrame(const Vec3& centre, const Vec3& size, double hole);

/// A plate of @a size (world units) centred at @a centre, with @a cols x @a rows vertical
/// through-holes of radius @a holeRadius at the centres of an even cols x rows grid of
/// cells (genus cols * rows). Each hole is a polygon of 4 * @a perSide vertices inscribed
/// in its circle, each on the ray from the hole's centre through a vertex of its cell's
/// boundary (every cell side cut into @a perSide equal pieces), so the plate is a ring of
/// quadrilaterals per cell and shares every cell-boundary vertex with its neighbour.
/// 24 * perSide triangles per hole plus 4 * perSide * (cols + rows) on the outer wall.
/// \pre cols, rows, perSide >= 1 and 0 < holeRadius < half the shorter cell side.
/// \throw std::invalid_argument otherwise.
TriangleMesh makePlateWithHoles(const Vec3& centre, const Vec3& size, int cols, int rows,
                                double holeRadius, int perSide);

/// A sphere of radius @a radius: an icosahedron subdivided @a subdivisions times with its
/// vertices on the sphere (20 * 4^subdivisions triangles). The faceted surface lies inside
/// the sphere by at most about radius * (pi / (5 * 2^subdivisions))^2 / 2.
TriangleMesh makeSphere(const Vec3& centre, double radius, int subdivisions);

}  // namespace nuoffset
