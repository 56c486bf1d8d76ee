#pragma once
// Exact Euclidean distance transform (isotropic voxel units), the linear-time
// separable lower-envelope algorithm (Felzenszwalb & Huttenlocher 2012), with
// the work restricted to lines that can hold finite distances.
//
// Semantics: for every voxel, the distance to the nearest *feature* voxel.
// This is scipy.ndimage.distance_transform_edt(input) with features = the
// zeros of `input` (VoxPoser calls it as edt(1 - target_map), so features are
// the target voxels). Results equal scipy's bit for bit: squared distances
// are exact integers and the distance is their correctly rounded sqrt.

#include <cstdint>

#include "vireskill/core/error.hpp"
#include "vireskill/export.hpp"
#include "vireskill/voxel/voxel_grid.hpp"

namespace vireskill {

/// Squared distance (exact integer) to the nearest voxel where `features` is
/// non-zero. `out` is reshaped to the same shape (its allocation reused).
/// Errors: invalid_argument when `features` is empty or has no feature voxel.
VIRESKILL_EXPORT Result<void> squared_distance_transform(const VoxelGrid<std::uint8_t>& features,
                                                         VoxelGrid<std::int32_t>& out);

/// Distance (sqrt of the squared distance) to the nearest feature voxel.
VIRESKILL_EXPORT Result<void> distance_transform(const VoxelGrid<std::uint8_t>& features, VoxelGrid<double>& out);

}  // namespace vireskill
