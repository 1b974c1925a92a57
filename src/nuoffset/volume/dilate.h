/// @file dilate.h
/// @brief Forward cure simulation: the part the machine builds from a toolpath (DESIGN
/// section 3, P = union of E_v over v in H).
#pragma once

#include "nuoffset/shape/cure_shape.h"
#include "nuoffset/volume/level_set.h"
#include "nuoffset/volume/morphology.h"

namespace nuoffset {

/// The predicted part's level set phi_P(p) = min over e in E_p of phi_H(p - e) (world
/// units, negative inside), the dilation of the toolpath H by the location-dependent cure
/// shape, for every active voxel p of @a toolpath. E_p stands in for E_v at v = p - e: the
/// shape varies over inches and e spans thousandths, which changes the result by far less
/// than a voxel. Computed with the erosion kernel on -phi_H and the reflected shape -E_p.
///
/// @param toolpath  a level set of H whose exterior band is at least extent(E)/voxel +
///                  halfWidth + 1 voxels deep (pass it as options.interiorBand: the side the
///                  shape reaches into) and interior band at least halfWidth voxels.
/// @param normals   if given, receives the Hermite normals of the result, as for
///                  erodeByCureShape (the gradient of phi_H at each voxel's minimiser).
/// @return          a level set named "predicted" with the output band options.halfWidth.
openvdb::FloatGrid::Ptr dilateByCureShape(const openvdb::FloatGrid& toolpath,
                                          const CureShape& shape, const MorphologyOptions& options,
                                          MorphologyStats* stats = nullptr,
                                          openvdb::Vec3SGrid::Ptr* normals = nullptr);

/// Give the erosion's own field @a toolpath (phi_H exact where |phi_H| < @a halfWidth voxels,
/// settled to +-halfWidth elsewhere; erodeByCureShape of @a part) the wide exterior band that
/// dilateByCureShape needs, in place and without fast sweeping. Every voxel of @a part's band
/// that the erosion settled outside becomes active with the first-order estimate
/// phi_F(v) + sigma_v(grad phi_F), clamped to [halfWidth, exteriorVoxels] voxels (world units
/// in the grid). Those values are lower than phi_F(v) + extent and at least halfWidth, where
/// the true phi_H is too; a value >= halfWidth never decides the dilation's result within its
/// output band (which is at most halfWidth), so the prediction there is the one from an exact
/// field: the estimates only guide the maximiser toward the toolpath surface. The background
/// becomes exteriorVoxels voxels. The dilation covers @a part's band: give the part an
/// exterior band wide enough for the predicted surface plus the output band.
void extendExteriorBand(openvdb::FloatGrid& toolpath, const openvdb::FloatGrid& part,
                        const CureShape& shape, double halfWidth, double exteriorVoxels);

/// The layered prediction: only the planes z_k = firstLayer + k * layerThickness (world
/// units) are drawn, and each drawn point v of H on a plane cures v + E_v below it. So
///     P = union over k of (H cut by z = z_k) + E,
/// which shows the layer steps on sloped faces. Same band requirements as dilateByCureShape.
/// The field is min over layers of max(g_k, -h, h - top), with h the height of the layer
/// above the voxel, top the shape's depth and g_k the minimum of phi_H on the layer plane
/// over the shape's slice at height clamp(h, 0, top): its zero set is P exactly; it is
/// continuous but not a distance field.
openvdb::FloatGrid::Ptr dilateLayered(const openvdb::FloatGrid& toolpath, const CureShape& shape,
                                      double layerThickness, double firstLayer,
                                      const MorphologyOptions& options,
                                      MorphologyStats* stats = nullptr);

}  // namespace nuoffset
