// LIBERO's categories and problem classes from registry.json; the assets directory.
#include "sim/libero_registry.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/json_internal.hpp"

namespace vireskill::sim::detail {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using json_detail::element_path;
using json_detail::fail;
using json_detail::member_path;
using json_detail::optional_field;

std::pair<double, double> range_of(const json& j, const std::string& path) {
  if (!j.is_array() || j.size() != 2) fail(path, "must be [min, max]");
  const double a = json_detail::num(j[0], element_path(path, 0)), b = json_detail::num(j[1], element_path(path, 1));
  if (a > b) fail(path, "min exceeds max");
  return {a, b};
}

std::array<float, 3> colour_of(const json& j, const std::string& path) {
  if (!j.is_array() || j.size() != 3) fail(path, "must be [r, g, b] in [0, 1]");
  std::array<float, 3> c{};
  for (std::size_t i = 0; i < 3; ++i) c[i] = static_cast<float>(json_detail::num_in(j[i], element_path(path, i), 0.0, 1.0));
  return c;
}

LiberoCategory read_category(const std::string& name, const json& j, const std::string& path) {
  json_detail::object(j, path);
  LiberoCategory c;
  c.name = name;
  c.asset = json_detail::str_field(j, "asset", path);
  c.display_name = json_detail::str_or(j, "display_name", path, name);
  if (const json* pl = optional_field(j, "placement")) {
    const std::string pp = member_path(path, "placement");
    json_detail::object(*pl, pp);
    if (const json* q = optional_field(*pl, "quat")) {
      if (!q->is_array() || q->size() != 4) fail(member_path(pp, "quat"), "must be [w, x, y, z]");
      Eigen::Quaterniond quat(json_detail::num((*q)[0], element_path(member_path(pp, "quat"), 0)),
                              json_detail::num((*q)[1], element_path(member_path(pp, "quat"), 1)),
                              json_detail::num((*q)[2], element_path(member_path(pp, "quat"), 2)),
                              json_detail::num((*q)[3], element_path(member_path(pp, "quat"), 3)));
      if (quat.norm() < 1e-6) fail(member_path(pp, "quat"), "must not be zero");
      c.placement_quat = quat.normalized();
    } else if (const json* y = optional_field(*pl, "yaw")) {
      c.placement_yaw = range_of(*y, member_path(pp, "yaw"));
    } else {
      fail(pp, "needs 'quat' or 'yaw'");
    }
  }
  if (const json* a = optional_field(j, "articulation"); a && !a->is_null()) {
    const std::string ap = member_path(path, "articulation");
    json_detail::object(*a, ap);
    LiberoArticulation art;
    auto opt = [&](const char* key) -> std::optional<std::pair<double, double>> {
      const json* v = optional_field(*a, key);
      if (!v || v->is_null()) return std::nullopt;
      return range_of(*v, member_path(ap, key));
    };
    art.open = opt("open");
    art.close = opt("close");
    art.turn_on = opt("turn_on");
    art.turn_off = opt("turn_off");
    if (const json* b = optional_field(*a, "open_below")) art.open_below = json_detail::boolean(*b, member_path(ap, "open_below"));
    if (const json* b = optional_field(*a, "close_above")) art.close_above = json_detail::boolean(*b, member_path(ap, "close_above"));
    if (const json* b = optional_field(*a, "turn_off_below"))
      art.turn_off_below = json_detail::boolean(*b, member_path(ap, "turn_off_below"));
    c.articulation = art;
  }
  if (const json* p = optional_field(j, "parts")) {
    const std::string pp = member_path(path, "parts");
    if (!p->is_object()) fail(pp, "must map joint names to part names");
    for (auto it = p->begin(); it != p->end(); ++it) c.parts[it.key()] = json_detail::str(it.value(), member_path(pp, it.key()));
  }
  if (const json* t = optional_field(j, "tint")) c.tint = colour_of(*t, member_path(path, "tint"));
  return c;
}

LiberoProblemClass read_problem(const std::string& name, const json& j, const std::string& path) {
  json_detail::object(j, path);
  LiberoProblemClass p;
  p.name = name;
  const json& surfaces = json_detail::field(j, "surfaces", path);
  json_detail::array(surfaces, member_path(path, "surfaces"));
  for (std::size_t i = 0; i < surfaces.size(); ++i)
    p.surfaces.push_back(json_detail::str(surfaces[i], element_path(member_path(path, "surfaces"), i)));
  if (const json* h = optional_field(j, "table_half")) {
    const std::string hp = member_path(path, "table_half");
    if (!h->is_array() || h->size() != 2) fail(hp, "must be [half_x, half_y] in metres");
    p.table_half = {json_detail::num_in((*h)[0], element_path(hp, 0), 0.1, 3.0, "metres"),
                    json_detail::num_in((*h)[1], element_path(hp, 1), 0.1, 3.0, "metres")};
  }
  if (const json* c = optional_field(j, "surface_rgba")) p.surface_rgba = colour_of(*c, member_path(path, "surface_rgba"));
  if (const json* b = optional_field(j, "shrink_ranges")) p.shrink_ranges = json_detail::boolean(*b, member_path(path, "shrink_ranges"));
  if (const json* z = optional_field(j, "zone_z")) p.zone_z = json_detail::num_in(*z, member_path(path, "zone_z"), -1.0, 1.0, "metres");
  if (const json* a = optional_field(j, "agentview")) {
    const std::string ap = member_path(path, "agentview");
    if (!a->is_array() || a->size() != 7) fail(ap, "must be [x, y, z, qw, qx, qy, qz]");
    std::array<double, 7> v{};
    for (std::size_t i = 0; i < 7; ++i) v[i] = json_detail::num_in((*a)[i], element_path(ap, i), -5.0, 5.0);
    p.agentview = v;
  }
  if (const json* o = optional_field(j, "region_offset")) {
    const std::string op = member_path(path, "region_offset");
    if (!o->is_array() || o->size() != 2) fail(op, "must be [x, y] in metres");
    p.region_offset = {json_detail::num_in((*o)[0], element_path(op, 0), -2.0, 2.0, "metres"),
                       json_detail::num_in((*o)[1], element_path(op, 1), -2.0, 2.0, "metres")};
  }
  return p;
}

}  // namespace

struct LiberoRegistry::ModelCache {
  std::mutex mutex;
  std::map<std::string, std::shared_ptr<const AssetModel>> models;
};

Result<std::shared_ptr<const LiberoRegistry>> LiberoRegistry::load(const std::string& assets_dir) {
  const fs::path file = fs::path(assets_dir) / "registry.json";
  std::ifstream in(file);
  if (!in) return make_error(ErrorCode::io_error, "libero: cannot read '" + file.string() + "'");
  std::stringstream text;
  text << in.rdbuf();
  const std::string body = text.str();
  const json doc = json::parse(body, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return make_error(ErrorCode::parse_error, "libero: " + file.string() + ": malformed JSON");
  return json_detail::read(
      [&]() -> Result<std::shared_ptr<const LiberoRegistry>> {
        auto reg = std::make_shared<LiberoRegistry>();
        reg->directory_ = assets_dir;
        reg->cache_ = std::make_shared<ModelCache>();
        json_detail::object(doc, "$");
        const json& cats = json_detail::field(doc, "categories", "$");
        json_detail::object(cats, "$.categories");
        for (auto it = cats.begin(); it != cats.end(); ++it)
          reg->categories_[it.key()] = read_category(it.key(), it.value(), member_path("$.categories", it.key()));
        const json& probs = json_detail::field(doc, "problems", "$");
        json_detail::object(probs, "$.problems");
        for (auto it = probs.begin(); it != probs.end(); ++it)
          reg->problems_[it.key()] = read_problem(it.key(), it.value(), member_path("$.problems", it.key()));
        return std::shared_ptr<const LiberoRegistry>(std::move(reg));
      },
      "libero: " + file.string());
}

Result<std::shared_ptr<const LiberoRegistry>> LiberoRegistry::shared() {
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const LiberoRegistry>> loaded;
  auto dir = libero_assets_directory();
  if (!dir) return dir.error();
  std::lock_guard lock(mutex);
  auto it = loaded.find(*dir);
  if (it != loaded.end()) return it->second;
  auto reg = load(*dir);
  if (!reg) return reg.error();
  loaded[*dir] = *reg;
  return *reg;
}

const LiberoCategory* LiberoRegistry::category(const std::string& name) const {
  auto it = categories_.find(name);
  return it == categories_.end() ? nullptr : &it->second;
}

const LiberoProblemClass* LiberoRegistry::problem(const std::string& name) const {
  auto it = problems_.find(name);
  return it == problems_.end() ? nullptr : &it->second;
}

std::vector<std::string> LiberoRegistry::category_names() const {
  std::vector<std::string> out;
  for (const auto& [name, c] : categories_) out.push_back(name);
  return out;
}

Result<std::shared_ptr<const AssetModel>> LiberoRegistry::model(const LiberoCategory& category) const {
  const std::string path = (fs::path(directory_) / category.asset).string();
  {
    std::lock_guard lock(cache_->mutex);
    auto it = cache_->models.find(path);
    if (it != cache_->models.end()) return it->second;
  }
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    return make_error(ErrorCode::not_found, "libero: the asset of category '" + category.name + "' is missing: " + path);
  auto model = read_asset(path);
  if (!model) return model.error();
  auto shared = std::make_shared<const AssetModel>(std::move(*model));
  std::lock_guard lock(cache_->mutex);
  cache_->models.emplace(path, shared);
  return shared;
}

Result<std::string> libero_assets_directory() {
  std::error_code ec;
  auto has_registry = [&](const fs::path& dir) { return fs::is_regular_file(dir / "registry.json", ec); };
  if (const char* env = std::getenv("VIRESKILL_LIBERO_ASSETS"); env && *env) {
    if (has_registry(env)) return std::string(env);
    return make_error(ErrorCode::not_found,
                      std::string("libero: VIRESKILL_LIBERO_ASSETS '") + env + "' has no registry.json");
  }
  for (const char* dir : {VIRESKILL_SIM_BUILD_LIBERO_ASSETS_DIR, VIRESKILL_SIM_INSTALL_LIBERO_ASSETS_DIR})
    if (has_registry(dir)) return std::string(dir);
  return make_error(ErrorCode::not_found, "libero: the LIBERO assets were not found; set VIRESKILL_LIBERO_ASSETS");
}

}  // namespace vireskill::sim::detail
