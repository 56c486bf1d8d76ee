#pragma once
// Separable Gaussian filter matching scipy.ndimage.gaussian_filter(input,
// sigma, mode='reflect', truncate=4.0) on float64 input bit for bit:
//  * kernel exp(-0.5 / sigma^2 * x^2) for x = -r..r, r = int(truncate * sigma + 0.5),
//    divided by its sum (summed in numpy's pairwise order);
//  * passes along axis 0, then 1, then 2;
//  * each output starts from centre * w0 and adds (left + right) * w_d from
//    the outermost tap inwards (scipy's symmetric-kernel loop);
//  * 'reflect' = half-sample symmetric extension (d c b a | a b c d | d c b a).
// Only taps whose inputs are non-zero are evaluated: adding (0 + 0) * w to a
// non-negative running sum changes nothing, so skipping them is exact.
// Results do not depend on the thread count (each output has one fixed
// operation order). Build without -ffast-math / FMA contraction for
// bit-identical results.

#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/export.hpp"
#include "vireskill/voxel/voxel_grid.hpp"

namespace vireskill {

struct GaussianOptions {
  double sigma = 10.0;    ///< standard deviation in voxels (> 0)
  double truncate = 4.0;  ///< kernel radius = int(truncate * sigma + 0.5) voxels (> 0)
  int threads = 1;        ///< OpenMP threads: 1 = this thread only, 0 = all cores; results are identical
};

/// scipy's normalised 1-D kernel, taps -r..r (size 2r + 1).
/// invalid_argument for sigma <= 0, truncate <= 0 or non-finite values.
VIRESKILL_EXPORT Result<std::vector<double>> gaussian_kernel(double sigma, double truncate = 4.0);

/// Filters `in` into `out` (reshaped to in's shape, allocation reused; must not alias `in`).
/// Errors: invalid_argument for an empty input, bad options, or aliasing.
/// Non-finite input values propagate as in scipy (validate beforehand if needed).
VIRESKILL_EXPORT Result<void> gaussian_filter(const VoxelGrid<double>& in, VoxelGrid<double>& out,
                                              const GaussianOptions& options = {});

}  // namespace vireskill
