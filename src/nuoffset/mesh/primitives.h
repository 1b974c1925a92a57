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

/// A sphere of radius @a radius: an icosahedron subdivided @a subdivisions times with its
/// vertices on the sphere (20 * 4^subdivisions triangles). The faceted surface lies inside
/// the sphere by at most about radius * (pi / (5 * 2^subdivisions))^2 / 2.
TriangleMesh makeSphere(const Vec3& centre, double radius, int subdivisions);

}  // namespace nuoffset
