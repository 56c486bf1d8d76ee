#pragma once
// Path post-processing primitives used by the ValueMapOptimiser, matching
// scipy.signal.savgol_filter(..., mode='interp', axis=0) and VoxPoser's
// calc_curvature (numpy.gradient central differences).

#include <vector>

#include <Eigen/Core>

#include "vireskill/core/error.hpp"
#include "vireskill/export.hpp"

namespace vireskill {

/// Savitzky-Golay smoothing of each coordinate, scipy's 'interp' edges: the
/// window_length / 2 points at each end come from a polynomial fitted to the
/// first / last window_length points. Even windows are allowed (the fit is
/// centred half a sample off, as in scipy). invalid_argument unless
/// 1 <= window_length <= points.size() and 0 <= polyorder < window_length.
VIRESKILL_EXPORT Result<std::vector<Eigen::Vector3d>> savgol_filter(const std::vector<Eigen::Vector3d>& points,
                                                                    int window_length, int polyorder);

/// |r' x r''| / |r'|^3 per point with numpy.gradient derivatives (one-sided
/// at the ends); NaN (0/0) becomes 0, as in VoxPoser. Fewer than 2 points
/// give all zeros.
VIRESKILL_EXPORT std::vector<double> path_curvature(const std::vector<Eigen::Vector3d>& points);

}  // namespace vireskill
