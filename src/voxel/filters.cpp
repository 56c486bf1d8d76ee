// Public EDT and Gaussian entry points over the shared kernels.
#include <cmath>
#include <string>

#include "vireskill/voxel/distance_transform.hpp"
#include "vireskill/voxel/gaussian_filter.hpp"
#include "voxel/kernels.hpp"

namespace vireskill {
using voxel_detail::numpy_pairwise_sum;

Result<std::vector<double>> gaussian_kernel(double sigma, double truncate) {
  if (!std::isfinite(sigma) || sigma <= 0.0)
    return make_error(ErrorCode::invalid_argument, "gaussian sigma must be finite and > 0");
  if (!std::isfinite(truncate) || truncate <= 0.0)
    return make_error(ErrorCode::invalid_argument, "gaussian truncate must be finite and > 0");
  const double r = truncate * sigma + 0.5;
  if (r > 4096.0) return make_error(ErrorCode::invalid_argument, "gaussian kernel radius above 4096 voxels");
  const int radius = static_cast<int>(r);
  const double factor = -0.5 / (sigma * sigma);  // numpy: -0.5 / sigma2 * x ** 2
  std::vector<double> phi(static_cast<std::size_t>(2 * radius + 1));
  for (int x = -radius; x <= radius; ++x)
    phi[static_cast<std::size_t>(x + radius)] = std::exp(factor * static_cast<double>(x * x));
  const double sum = numpy_pairwise_sum(phi.data(), phi.size());
  for (double& p : phi) p = p / sum;
  return phi;
}

Result<void> gaussian_filter(const VoxelGrid<double>& in, VoxelGrid<double>& out, const GaussianOptions& options) {
  if (in.empty()) return make_error(ErrorCode::invalid_argument, "gaussian_filter: empty input grid");
  if (&in == &out) return make_error(ErrorCode::invalid_argument, "gaussian_filter: output must not alias the input");
  auto kernel = gaussian_kernel(options.sigma, options.truncate);
  if (!kernel) return std::move(kernel).error();
  const GridShape s = in.shape();
  voxel_detail::Box nz;
  const auto data = in.data();
  for (int i = 0; i < s.nx; ++i)
    for (int j = 0; j < s.ny; ++j) {
      const double* row = data.data() + in.linear_index(i, j, 0);
      for (int k = 0; k < s.nz; ++k)
        if (row[k] != 0.0) nz.include(i, j, k);
    }
  if (auto r = out.reshape(s, 0.0); !r) return r;
  if (nz.empty()) return ok();
  voxel_detail::GaussianScratch scratch;
  // Write into a temporary box-shaped region of `out`; outside the returned box it stays zero.
  const voxel_detail::Box ob = voxel_detail::gaussian_boxed(data.data(), nz, out.data().data(), s, *kernel,
                                                            voxel_detail::resolve_threads(options.threads), scratch);
  (void)ob;
  return ok();
}

Result<void> squared_distance_transform(const VoxelGrid<std::uint8_t>& features, VoxelGrid<std::int32_t>& out) {
  if (features.empty()) return make_error(ErrorCode::invalid_argument, "distance transform: empty feature grid");
  const GridShape s = features.shape();
  voxel_detail::Box fb;
  const auto f = features.data();
  for (int i = 0; i < s.nx; ++i)
    for (int j = 0; j < s.ny; ++j) {
      const std::uint8_t* row = f.data() + features.linear_index(i, j, 0);
      for (int k = 0; k < s.nz; ++k)
        if (row[k]) fb.include(i, j, k);
    }
  if (fb.empty()) return make_error(ErrorCode::invalid_argument, "distance transform: no feature voxel");
  if (auto r = out.reshape_for_overwrite(s); !r) return r;
  voxel_detail::EdtScratch scratch;
  voxel_detail::squared_edt(f.data(), fb, out.data().data(), s, scratch, 1);
  return ok();
}

Result<void> distance_transform(const VoxelGrid<std::uint8_t>& features, VoxelGrid<double>& out) {
  VoxelGrid<std::int32_t> sq;
  if (auto r = squared_distance_transform(features, sq); !r) return r;
  if (auto r = out.reshape_for_overwrite(features.shape()); !r) return r;
  auto src = sq.data();
  auto dst = out.data();
  for (std::size_t q = 0; q < src.size(); ++q) dst[q] = std::sqrt(static_cast<double>(src[q]));
  return ok();
}

}  // namespace vireskill
