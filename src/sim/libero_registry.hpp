#pragma once
// Private: LIBERO's object categories and problem classes, as data
// (src/sim/libero_assets/registry.json, written from LIBERO's object and
// problem classes; docs/sim.md, "LIBERO's task files"), and the assets
// directory they are found in.

#include <array>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sim/libero_asset.hpp"
#include "vireskill/core/error.hpp"

namespace vireskill::sim::detail {

/// How LIBERO decides an articulated object's state from one joint's value.
struct LiberoArticulation {
  std::optional<std::pair<double, double>> open, close, turn_on, turn_off;
  bool open_below = false;   ///< open when q < max(open) (else q > min(open))
  bool close_above = false;  ///< closed when q > min(close) (else q < max(close))
  bool turn_off_below = true;  ///< off when q < max(turn_off) (else q > min(turn_off))

  [[nodiscard]] bool is_open(double q) const {
    if (!open) return false;
    return open_below ? q < open->second : q > open->first;
  }
  [[nodiscard]] bool is_closed(double q) const {
    if (!close) return false;
    return close_above ? q > close->first : q < close->second;
  }
  [[nodiscard]] bool is_on(double q) const { return turn_on && q >= turn_on->first; }
  [[nodiscard]] bool is_off(double q) const {
    if (!turn_off) return false;
    return turn_off_below ? q < turn_off->second : q > turn_off->first;
  }
};

struct LiberoCategory {
  std::string name;            ///< "akita_black_bowl"
  std::string asset;           ///< relative to the assets directory
  std::string display_name;    ///< "akita black bowl"
  /// The rotation LIBERO's samplers give a movable object (its quaternion
  /// order mix-up included; docs/libero_reference_notes.md section 1): a fixed
  /// quaternion, else a yaw drawn from `placement_yaw`. Fixtures turn by their
  /// region's yaw only.
  std::optional<Eigen::Quaterniond> placement_quat;
  std::pair<double, double> placement_yaw{0.0, 0.0};
  std::optional<LiberoArticulation> articulation;
  std::map<std::string, std::string> parts;  ///< joint -> part name shown to planners ("top_level" -> "top drawer")
  std::array<float, 3> tint{0.6f, 0.6f, 0.6f};
};

struct LiberoProblemClass {
  std::string name;                       ///< lower case, e.g. "libero_tabletop_manipulation"
  std::vector<std::string> surfaces;      ///< fixture names that are the work surface ("main_table")
  std::array<double, 2> table_half{0.5, 0.6};
  std::array<float, 3> surface_rgba{0.78f, 0.7f, 0.58f};
  double zone_z = -0.005;                 ///< LIBERO's goal zones' centre height relative to the surface top
  std::array<double, 2> region_offset{0.0, 0.0};  ///< added to surface region ranges (LIBERO's workspace_offset)
  /// LIBERO's TableRegionSampler: a movable object's range shrinks by its
  /// horizontal radius on each side (swapped when that leaves nothing).
  bool shrink_ranges = false;
  /// LIBERO's agentview camera for the class: position relative to the
  /// table top's centre (m) and MuJoCo quaternion (w, x, y, z); none for
  /// classes without a table (the world's own front camera then).
  std::optional<std::array<double, 7>> agentview;
};

class LiberoRegistry {
 public:
  /// The registry of `assets_dir` (its registry.json). io_error / parse_error.
  static Result<std::shared_ptr<const LiberoRegistry>> load(const std::string& assets_dir);
  /// The registry of the default assets directory (cached).
  static Result<std::shared_ptr<const LiberoRegistry>> shared();

  [[nodiscard]] const LiberoCategory* category(const std::string& name) const;
  [[nodiscard]] const LiberoProblemClass* problem(const std::string& name) const;
  /// The category's object model, read once (not_found when its XML is absent).
  [[nodiscard]] Result<std::shared_ptr<const AssetModel>> model(const LiberoCategory& category) const;
  [[nodiscard]] const std::string& directory() const { return directory_; }
  [[nodiscard]] std::vector<std::string> category_names() const;

 private:
  std::string directory_;
  std::map<std::string, LiberoCategory> categories_;
  std::map<std::string, LiberoProblemClass> problems_;
  struct ModelCache;
  std::shared_ptr<ModelCache> cache_;
};

/// $VIRESKILL_LIBERO_ASSETS, else the source tree's src/sim/libero_assets,
/// else the install prefix's share/vireskill/libero_assets. not_found when none has a registry.json.
Result<std::string> libero_assets_directory();

}  // namespace vireskill::sim::detail
