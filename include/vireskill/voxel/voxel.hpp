#pragma once
// The voxel module's public API in one include.

#include "vireskill/voxel/distance_transform.hpp"
#include "vireskill/voxel/gaussian_filter.hpp"
#include "vireskill/voxel/path_smoothing.hpp"
#include "vireskill/voxel/value_map_optimiser.hpp"
#include "vireskill/voxel/value_maps.hpp"
#include "vireskill/voxel/voxel_grid.hpp"
#include "vireskill/voxel/waypoints.hpp"
#include "vireskill/voxel/workspace_mapping.hpp"
