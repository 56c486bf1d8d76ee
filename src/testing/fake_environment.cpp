#include "vireskill/testing/fake_environment.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "vireskill/core/encoding.hpp"

namespace vireskill::testing {
namespace {
// splitmix64: a tiny, well-mixed, portable generator for seed-derived jitter.
double uniform(std::uint64_t& s) { return splitmix64_unit(s); }

std::array<std::uint8_t, 3> colour_of(const std::string& name) {
  const std::uint64_t h = fnv1a64(name, 1469598103934665603ULL);  // the basis the fake's colours were first drawn with
  return {static_cast<std::uint8_t>(64 + h % 192), static_cast<std::uint8_t>(64 + (h >> 8) % 192),
          static_cast<std::uint8_t>(64 + (h >> 16) % 192)};
}
}  // namespace

FakeEnvironment::FakeEnvironment(FakeSceneConfig config) : config_(std::move(config)) {
  for (const auto& o : config_.objects) boxes_[o.name] = o.box;
  ee_.pose = config_.default_pose;
}

Result<SceneInfo> FakeEnvironment::reset(const Task&, std::uint64_t seed) {
  seed_ = seed;
  ++resets_;
  clock_ = 0.0;
  frames_.clear();
  boxes_.clear();
  std::uint64_t s = seed;
  for (const auto& o : config_.objects) {
    Aabb b = o.box;
    if (o.movable && config_.position_jitter > 0.0) {
      const Eigen::Vector3d d((2 * uniform(s) - 1) * config_.position_jitter,
                              (2 * uniform(s) - 1) * config_.position_jitter, 0.0);
      b.min += d;
      b.max += d;
    }
    boxes_[o.name] = b;
  }
  ee_ = EndEffectorState{config_.default_pose, 1.0, std::nullopt};
  return SceneInfo{object_names(), config_.workspace};
}

std::vector<std::string> FakeEnvironment::object_names() const {
  std::vector<std::string> names;
  for (const auto& o : config_.objects) names.push_back(o.name);
  return names;
}

const Aabb* FakeEnvironment::box(std::string_view name) const {
  auto it = boxes_.find(std::string(name));
  return it == boxes_.end() ? nullptr : &it->second;
}

Result<ObjectObservation> FakeEnvironment::detect(std::string_view name) {
  const Aabb* b = box(name);
  if (!b) return make_error(ErrorCode::not_found, "no object named '" + std::string(name) + "' in the scene");
  if (hidden_.count(std::string(name)))
    return make_error(ErrorCode::not_found, "'" + std::string(name) + "' is not visible from the cameras");
  ObjectObservation obs;
  obs.name = std::string(name);
  obs.aabb = *b;
  obs.normal = Eigen::Vector3d::UnitZ();
  for (const auto& o : config_.objects)
    if (o.name == obs.name && o.normal.allFinite() && o.normal.norm() > 1e-9) obs.normal = o.normal.normalized();
  // A 3x3x3 lattice over the box (and each of its parts, carried along as the
  // box has moved from where the config put it) stands in for a perceived point cloud.
  std::vector<Aabb> boxes{*b};
  for (const auto& o : config_.objects)
    if (o.name == obs.name)
      for (const Aabb& part : o.parts) {
        const Eigen::Vector3d moved = b->min - o.box.min;
        boxes.push_back(Aabb{part.min + moved, part.max + moved});
      }
  for (const Aabb& pb : boxes) {
    obs.aabb.min = obs.aabb.min.cwiseMin(pb.min);
    obs.aabb.max = obs.aabb.max.cwiseMax(pb.max);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k)
          obs.points.points.push_back(pb.min + Eigen::Vector3d(i / 2.0, j / 2.0, k / 2.0).cwiseProduct(pb.extent()));
  }
  obs.position = b->center();
  if (auto v = visible_.find(obs.name); v != visible_.end() && v->second < 1.0) {
    const double cut = obs.aabb.min.x() + std::max(v->second, 1e-3) * obs.aabb.extent().x() + 1e-9;
    std::erase_if(obs.points.points, [cut](const Eigen::Vector3d& p) { return p.x() > cut; });
    obs.aabb = Aabb::of(obs.points.points);
    obs.position = obs.aabb.center();
  }
  return obs;
}

PointCloud FakeEnvironment::scene_points() {
  PointCloud pc;
  for (const auto& o : config_.objects) {
    if (ee_.holding && *ee_.holding == o.name) continue;  // held objects move with the robot
    auto obs = detect(o.name);
    if (!obs) continue;  // hidden: the cameras see none of its points
    pc.points.insert(pc.points.end(), obs->points.points.begin(), obs->points.points.end());
  }
  return pc;
}

Result<FollowReport> FakeEnvironment::follow(const Trajectory& trajectory, int step_index) {
  ++follows_;
  FollowReport report;
  for (const auto& w : trajectory.waypoints) {
    if (!w.pose.is_finite())
      return make_error(ErrorCode::invalid_argument, "FakeEnvironment::follow got a non-finite waypoint");
    const Eigen::Vector3d delta = w.pose.position - ee_.pose.position;
    ee_.pose = w.pose;
    if (ee_.holding) {
      Aabb& b = boxes_[*ee_.holding];
      b.min += delta;
      b.max += delta;
    }
    grasp_or_release(w.gripper);
    clock_ += 0.1;
    record_frame(step_index);
    report.outcomes.push_back(WaypointOutcome::reached);
  }
  return report;
}

void FakeEnvironment::grasp_or_release(double gripper) {
  const bool close = gripper < 0.5;
  if (close && !ee_.holding && ee_.gripper_opening >= 0.5) {
    for (const auto& o : config_.objects) {
      if (!o.movable) continue;
      if (boxes_[o.name].contains(ee_.pose.position, config_.grasp_tolerance)) {
        if (!slippery_.count(o.name)) ee_.holding = o.name;
        break;
      }
    }
  } else if (!close && ee_.holding) {
    const std::string name = *ee_.holding;
    ee_.holding.reset();
    drop(name);
  }
  ee_.gripper_opening = close ? 0.0 : 1.0;
}

void FakeEnvironment::drop(const std::string& name) {
  Aabb& b = boxes_[name];
  double support = config_.table_height;
  for (const auto& [other, ob] : boxes_) {
    if (other == name) continue;
    const bool over = b.center().x() >= ob.min.x() && b.center().x() <= ob.max.x() &&
                      b.center().y() >= ob.min.y() && b.center().y() <= ob.max.y();
    if (over && ob.max.z() <= b.min.z() + 1e-9) support = std::max(support, ob.max.z());
  }
  const double dz = support - b.min.z();
  b.min.z() += dz;
  b.max.z() += dz;
}

void FakeEnvironment::record_frame(int step_index) {
  const int n = std::max(1, config_.frame_size);
  Frame f;
  f.width = f.height = n;
  f.rgb.assign(static_cast<std::size_t>(n) * n * 3, 0);
  f.timestamp = clock_;
  f.step_index = step_index;
  const Aabb& ws = config_.workspace;
  auto pixel = [&](const Eigen::Vector3d& p) {
    // Top-down view: rows follow x (back to front), columns follow y (left to right).
    const int r = std::clamp(static_cast<int>((p.x() - ws.min.x()) / (ws.extent().x()) * n), 0, n - 1);
    const int c = std::clamp(static_cast<int>((p.y() - ws.min.y()) / (ws.extent().y()) * n), 0, n - 1);
    return static_cast<std::size_t>(r * n + c) * 3;
  };
  for (const auto& o : config_.objects) {
    const auto col = colour_of(o.name);
    const auto at = pixel(boxes_[o.name].center());
    std::copy(col.begin(), col.end(), f.rgb.begin() + static_cast<std::ptrdiff_t>(at));
  }
  const auto at = pixel(ee_.pose.position);
  std::fill_n(f.rgb.begin() + static_cast<std::ptrdiff_t>(at), 3, std::uint8_t{255});
  frames_.push_back(std::move(f));
}

bool FakeEnvironment::success() { return config_.success ? config_.success(*this) : false; }

std::optional<SceneState> FakeEnvironment::state() const {
  SceneState s;
  for (const auto& o : config_.objects) {
    const Aabb& b = boxes_.at(o.name);
    s.objects.push_back({o.name, Pose{b.center(), Eigen::Quaterniond::Identity()}, b});
  }
  for (const auto& a : config_.objects)
    for (const auto& b : config_.objects)
      if (a.name < b.name && boxes_.at(a.name).overlaps(boxes_.at(b.name))) s.contacts.emplace_back(a.name, b.name);
  s.held = ee_.holding;
  s.end_effector = ee_;
  for (const auto& [name, pred] : config_.predicates) s.predicates[name] = pred(*this);
  return s;
}

FakePredicate FakeEnvironment::on(std::string a, std::string b) {
  return [a = std::move(a), b = std::move(b)](const FakeEnvironment& env) {
    const Aabb* ba = env.box(a);
    const Aabb* bb = env.box(b);
    if (!ba || !bb) return false;
    if (env.end_effector().holding && *env.end_effector().holding == a) return false;
    const Eigen::Vector3d c = ba->center();
    return std::abs(ba->min.z() - bb->max.z()) <= 0.01 && c.x() >= bb->min.x() && c.x() <= bb->max.x() &&
           c.y() >= bb->min.y() && c.y() <= bb->max.y();
  };
}

FakePredicate FakeEnvironment::held(std::string a) {
  return [a = std::move(a)](const FakeEnvironment& env) {
    return env.end_effector().holding && *env.end_effector().holding == a;
  };
}

FakePredicate FakeEnvironment::all_of(std::vector<FakePredicate> parts) {
  return [parts = std::move(parts)](const FakeEnvironment& env) {
    return std::all_of(parts.begin(), parts.end(), [&](const FakePredicate& p) { return p(env); });
  };
}

}  // namespace vireskill::testing
