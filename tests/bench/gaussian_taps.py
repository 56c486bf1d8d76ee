#!/usr/bin/python3
"""How much arithmetic the exact Gaussian of the benchmark scene must do.

Counts, pass by pass, the (output, tap pair) products that the optimiser's
exact Gaussian (src/voxel/kernels.cpp, gaussian_boxed) computes on the voxel
benchmark's scene (tests/support/voxel_scene.hpp): the passes run along x,
y and z over the box of non-zero input grown by the kernel radius, and a tap
pair is skipped only when both of its source rows are zero. Each pair is two
loads, two adds and a multiply per 4 outputs, in scipy's order (no FMA), so
pairs / 4 cycles at two loads per cycle is the kernel's floor.

  /usr/bin/python3 tests/bench/gaussian_taps.py [MAP_SIZE] [GHZ]    (default 100, 2.1)
"""
import sys

import numpy as np


def reflect(q, n):
    period = 2 * n
    m = q % period
    return m if m < n else period - 1 - m


def scene(n):
    avoid = np.zeros((n, n, n), dtype=bool)

    def at(f):
        return int(f * (n - 1))

    b = max(2, n // 8)
    for fx, fy, fz in [(0.5, 0.5, 0.5), (0.3, 0.6, 0.2), (0.7, 0.3, 0.6)]:
        c = (at(fx), at(fy), at(fz))
        avoid[c[0]:c[0] + b + 1, c[1]:c[1] + b + 1, c[2]:c[2] + b + 1] = True
    return avoid


def taps(nonzero, p, radius, n):
    return sum(1 for d in range(1, radius + 1) if nonzero[reflect(p - d, n)] or nonzero[reflect(p + d, n)])


def spread(nz, axis, radius, n):
    """Where a pass along `axis` writes non-zero values: any source within the radius (reflected)."""
    out = np.zeros_like(nz)
    moved = np.moveaxis(nz, axis, 0)
    dst = np.moveaxis(out, axis, 0)
    for p in range(n):
        dst[p] = moved[[reflect(q, n) for q in range(p - radius, p + radius + 1)]].any(axis=0)
    return out


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    ghz = float(sys.argv[2]) if len(sys.argv) > 2 else 2.1
    radius = int(4.0 * 10.0 + 0.5)  # sigma 10, truncate 4
    nz = scene(n)
    idx = np.argwhere(nz)
    lo, hi = idx.min(axis=0), idx.max(axis=0)
    grown = lambda a: (max(0, lo[a] - radius), min(n - 1, hi[a] + radius))  # noqa: E731
    zlen = hi[2] - lo[2] + 1
    total = 0
    # x: rows (i, j, the box's z range) for j in the box; sources flagged per column j.
    x_pairs = 0
    for j in range(lo[1], hi[1] + 1):
        src = nz[:, j, lo[2]:hi[2] + 1].any(axis=1)
        x_pairs += sum(taps(src, i, radius, n) for i in range(grown(0)[0], grown(0)[1] + 1)) * zlen
    p0 = spread(nz, 0, radius, n)
    # y: rows (i, j, the box's z range) for i in the grown x range; sources flagged per plane i.
    y_pairs = 0
    for i in range(grown(0)[0], grown(0)[1] + 1):
        src = p0[i, :, lo[2]:hi[2] + 1].any(axis=1)
        y_pairs += sum(taps(src, j, radius, n) for j in range(grown(1)[0], grown(1)[1] + 1)) * zlen
    p1 = spread(p0, 1, radius, n)
    # z: each plane i's (j, k) slab, rows along y of the grown y range; sources flagged per plane.
    z_pairs = 0
    ylen = grown(1)[1] - grown(1)[0] + 1
    for i in range(grown(0)[0], grown(0)[1] + 1):
        src = np.zeros(n, dtype=bool)
        src[lo[2]:hi[2] + 1] = p1[i, grown(1)[0]:grown(1)[1] + 1, lo[2]:hi[2] + 1].any(axis=0)
        z_pairs += sum(taps(src, k, radius, n) for k in range(grown(2)[0], grown(2)[1] + 1)) * ylen
    total = x_pairs + y_pairs + z_pairs
    print("map %d: output x tap pairs  x %.1f M  y %.1f M  z %.1f M  total %.1f M" %
          (n, x_pairs / 1e6, y_pairs / 1e6, z_pairs / 1e6, total / 1e6))
    print("floor at two loads per cycle, %.1f GHz: %.2f ms" % (ghz, total / 4 / (ghz * 1e9) * 1e3))


if __name__ == "__main__":
    main()
