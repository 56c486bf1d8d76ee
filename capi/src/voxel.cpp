// vsk_optimiser / vsk_optimiser_run: the value-map optimiser on the caller's
// buffers. The maps are read in place (ConstVoxelMap), so the C call costs
// the C++ call plus argument checks.
#include "capi/src/json_forms.hpp"
#include "vireskill/voxel/value_map_optimiser.hpp"

struct vsk_optimiser {
  vireskill::ValueMapOptimiser optimiser;
};

namespace vireskill::capi {
namespace {

/// A map argument as the optimiser reads it; `name` for the messages.
Result<ConstVoxelMap> map_of(const vsk_voxel_map& m, const char* name, bool required) {
  if (!m.data) {
    if (required) return make_error(ErrorCode::invalid_argument, std::string("request->") + name + ".data is NULL");
    return ConstVoxelMap{};
  }
  const GridShape shape{m.size_x, m.size_y, m.size_z};
  if (!shape.valid())
    return make_error(ErrorCode::invalid_argument, std::string("request->") + name + " shape " + shape.to_string() +
                                                       " is invalid (each size >= 1, at most 512^3 voxels)");
  if (m.length != shape.size())
    return make_error(ErrorCode::invalid_argument, std::string("request->") + name + ".length is " +
                                                       std::to_string(m.length) + "; a " + shape.to_string() +
                                                       " map has " + std::to_string(shape.size()) + " voxels");
  return ConstVoxelMap{shape, m.data};
}

}  // namespace
}  // namespace vireskill::capi

using namespace vireskill;
using namespace vireskill::capi;

extern "C" {

int vsk_optimiser_create(vsk_optimiser** out, const char* config_json) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    OptimiserConfig config;
    if (config_json) {
      auto c = optimiser_config_from_json(config_json);
      if (!c) return set_error(c.error());
      config = *c;
    }
    auto o = ValueMapOptimiser::create(config);
    if (!o) return set_error(o.error());
    *out = new vsk_optimiser{std::move(*o)};
    return VSK_OK;
  });
}

void vsk_optimiser_destroy(vsk_optimiser* optimiser) { delete optimiser; }

int vsk_optimiser_run(vsk_optimise_result* out_result, double* out_path, size_t path_capacity, vsk_optimiser* optimiser,
                      const vsk_optimise_request* request, vsk_cancel* cancel) {
  return guarded([&]() -> int {
    if (out_result) {
      if (int rc = check_size(out_result, "out_result")) return rc;
      *out_result = vsk_optimise_result{sizeof(vsk_optimise_result), 0, 0, 0, 0, 0};
    }
    VSK_REQUIRE(optimiser);
    if (int rc = check_size(request, "request")) return rc;
    if (path_capacity > 0 && !out_path)
      return set_error(ErrorCode::invalid_argument, "out_path is NULL with path_capacity > 0");
    auto affordance = map_of(request->affordance, "affordance", true);
    if (!affordance) return set_error(affordance.error());
    auto avoidance = map_of(request->avoidance, "avoidance", false);
    if (!avoidance) return set_error(avoidance.error());
    PlanRequest r;
    r.start = VoxelIndex(request->start[0], request->start[1], request->start[2]);
    r.affordance = *affordance;
    r.avoidance = *avoidance;
    r.object_centric = request->object_centric != 0;
    auto path = optimiser->optimiser.optimise(r, control_of(cancel));
    if (!path) return set_error(path.error());
    if (out_result) {
      out_result->path_length = path->path.size();
      out_result->raw_path_length = path->raw_path.size();
      out_result->reached_target = path->reached_target ? 1 : 0;
      out_result->stopped = path->stopped ? 1 : 0;
      out_result->expansions = path->expansions;
    }
    if (path->path.size() > path_capacity)
      return set_error(ErrorCode::out_of_range, "path_capacity is " + std::to_string(path_capacity) +
                                                    " points; the path has " + std::to_string(path->path.size()) +
                                                    " (result->path_length)");
    for (size_t i = 0; i < path->path.size(); ++i)
      for (int a = 0; a < 3; ++a) out_path[3 * i + static_cast<size_t>(a)] = path->path[i][a];
    return VSK_OK;
  });
}

}  // extern "C"
