// CollisionWorld on FCL 0.7: one dynamic AABB tree over every scene box; the
// gripper and the held object are query boxes built per call (so const
// queries share no mutable state and may run concurrently).

#include "vireskill/motion/collision_world.hpp"

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/geometry/shape/capsule.h>

#include <algorithm>
#include <array>
#include <tuple>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_set>
#include <utility>

#include "motion/pose_math.hpp"
#include "vireskill/core/log.hpp"

namespace vireskill {
namespace {

enum class EntityKind { box, cloud, table };

struct Entity {
  std::string name;
  EntityKind kind = EntityKind::box;
  std::vector<OrientedBox> boxes;  // world frame (for the held object: at attach time)
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> objects;
  bool allowed = false;
};

std::unique_ptr<fcl::CollisionObjectd> make_object(const OrientedBox& b, double inflate, void* user) {
  const Eigen::Vector3d side = 2.0 * (b.half_extents.array() + inflate).matrix();
  auto geom = std::make_shared<fcl::Boxd>(side.x(), side.y(), side.z());
  auto obj = std::make_unique<fcl::CollisionObjectd>(geom, motion_detail::to_isometry(b.pose));
  obj->computeAABB();
  obj->setUserData(user);
  return obj;
}

struct QueryData {
  const Entity* hit = nullptr;
};

bool collide_callback(fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* cdata) {
  auto* data = static_cast<QueryData*>(cdata);
  const auto* entity = static_cast<const Entity*>(o1->getUserData() ? o1->getUserData() : o2->getUserData());
  if (entity == nullptr || entity->allowed) return false;
  fcl::CollisionRequestd request;  // one contact is enough: we only need "touches"
  fcl::CollisionResultd result;
  fcl::collide(o1, o2, request, result);
  if (result.isCollision()) {
    data->hit = entity;
    return true;  // stop the broadphase traversal
  }
  return false;
}

bool finite_positive(double v) { return std::isfinite(v) && v > 0.0; }

}  // namespace

struct CollisionWorld::Impl {
  CollisionWorldOptions options;
  std::vector<std::unique_ptr<Entity>> entities;  // stable addresses: FCL objects point back at them
  std::unique_ptr<Entity> held;
  std::vector<Eigen::Isometry3d> held_relative;  // held boxes relative to the TCP
  std::unique_ptr<fcl::DynamicAABBTreeCollisionManagerd> manager;
  double held_radius = 0.0;  // farthest held-box corner from the TCP

  Entity* find(std::string_view name) const {
    for (const auto& e : entities)
      if (e->name == name) return e.get();
    return nullptr;
  }

  // Mutations are rare (scene updates), so rebuild the tree rather than patch it.
  void rebuild() {
    manager = std::make_unique<fcl::DynamicAABBTreeCollisionManagerd>();
    std::vector<fcl::CollisionObjectd*> all;
    for (const auto& e : entities)
      for (const auto& o : e->objects) all.push_back(o.get());
    if (!all.empty()) manager->registerObjects(all);
    manager->setup();
  }

  Result<void> check_new_name(const std::string& name) const {
    if (name.empty()) return make_error(ErrorCode::invalid_argument, "collision entity name must not be empty");
    if (find(name) != nullptr || (held && held->name == name))
      return make_error(ErrorCode::invalid_argument, "collision entity '" + name + "' already exists");
    return ok();
  }

  void add_entity(std::unique_ptr<Entity> e) {
    for (const auto& b : e->boxes) e->objects.push_back(make_object(b, 0.0, e.get()));
    entities.push_back(std::move(e));
    rebuild();
  }

  // Inflation and maximum gripper-point travel between samples per strictness.
  double inflation(SegmentCheck c) const { return c == SegmentCheck::plan ? options.safety_margin : 0.4 * options.safety_margin; }
  double spacing(SegmentCheck c) const { return c == SegmentCheck::plan ? 0.5 * options.safety_margin : 0.4 * options.safety_margin; }

  // The query shapes (gripper boxes at one opening interval, held boxes) in
  // the TCP frame, built once per query and moved to each sampled pose.
  struct QueryShapes {
    std::vector<std::unique_ptr<fcl::CollisionObjectd>> objects;
    std::vector<Eigen::Isometry3d> local;  // shape pose in the TCP frame
    std::vector<Eigen::Vector3d> half;     // inflated half extents
  };

  QueryShapes shapes(double opening_min, double opening_max, double margin) const {
    QueryShapes q;
    for (const auto& b : options.gripper.boxes(Pose{}, opening_min, opening_max)) {
      q.objects.push_back(make_object(b, margin, nullptr));
      q.local.push_back(motion_detail::to_isometry(b.pose));
      q.half.push_back((b.half_extents.array() + margin).matrix());
    }
    if (held)
      for (std::size_t i = 0; i < held->boxes.size(); ++i) {
        q.objects.push_back(make_object(held->boxes[i], margin, nullptr));
        q.local.push_back(held_relative[i]);
        q.half.push_back((held->boxes[i].half_extents.array() + margin).matrix());
      }
    return q;
  }

  // One broadphase query with a box holding every pose of every (inflated)
  // shape along the motion: the shapes at both ends, grown by how far a point
  // can leave the straight line while rotating (<= radius * angle). When that
  // box touches nothing, the whole motion is free without sampling it.
  bool sweep_is_free(const QueryShapes& q, const Pose& from, const Pose& to, double radius) const {
    Aabb bound{Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()),
               Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity())};
    for (const Pose* end : {&from, &to}) {
      const Eigen::Isometry3d t = motion_detail::to_isometry(*end);
      for (std::size_t i = 0; i < q.local.size(); ++i) {
        OrientedBox b;
        b.pose = motion_detail::from_isometry(t * q.local[i]);
        b.half_extents = q.half[i];
        bound = bound.merged(b.bounds());
      }
    }
    const double bulge = radius * motion_detail::rotation_angle(from.orientation, to.orientation);
    OrientedBox sweep;
    sweep.pose.position = bound.center();
    sweep.half_extents = (0.5 * bound.extent()).array() + bulge + 1e-9;
    if (!sweep.half_extents.allFinite()) return false;
    auto probe = make_object(sweep, 0.0, nullptr);
    QueryData data;
    manager->collide(probe.get(), &data, collide_callback);
    return data.hit == nullptr;
  }

  double sweep_radius() const { return std::max(options.gripper.reach_radius(), held_radius); }

  const Entity* query(QueryShapes& q, const Pose& tcp) const {
    QueryData data;
    const Eigen::Isometry3d t = motion_detail::to_isometry(tcp);
    for (std::size_t i = 0; i < q.objects.size(); ++i) {
      q.objects[i]->setTransform(t * q.local[i]);
      q.objects[i]->computeAABB();
      manager->collide(q.objects[i].get(), &data, collide_callback);
      if (data.hit != nullptr) return data.hit;
    }
    return nullptr;
  }
};

CollisionWorld::CollisionWorld(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
CollisionWorld::CollisionWorld(CollisionWorld&&) noexcept = default;
CollisionWorld& CollisionWorld::operator=(CollisionWorld&&) noexcept = default;
CollisionWorld::~CollisionWorld() = default;

Result<CollisionWorld> CollisionWorld::create(CollisionWorldOptions options) {
  if (!options.workspace.valid() || !(options.workspace.extent().array() > 0.0).all())
    return make_error(ErrorCode::invalid_argument, "collision world workspace must be a finite box with volume");
  if (!finite_positive(options.voxel_size))
    return make_error(ErrorCode::invalid_argument, "collision world voxel_size must be > 0");
  if (!finite_positive(options.safety_margin))
    return make_error(ErrorCode::invalid_argument, "collision world safety_margin must be > 0");
  if (!std::isfinite(options.table_point_tolerance) || options.table_point_tolerance < 0.0 ||
      !std::isfinite(options.object_point_tolerance) || options.object_point_tolerance < 0.0)
    return make_error(ErrorCode::invalid_argument, "collision world point tolerances must be finite and >= 0");
  if (options.table_height && !std::isfinite(*options.table_height))
    return make_error(ErrorCode::invalid_argument, "collision world table_height must be finite");
  if (auto g = options.gripper.validate(); !g) return std::move(g).error();

  auto impl = std::make_unique<Impl>();
  impl->options = std::move(options);
  if (impl->options.table_height) {
    // A slab under the table top, wider than the workspace so nothing reaches around it.
    const Aabb& ws = impl->options.workspace;
    const double top = *impl->options.table_height;
    const Eigen::Vector3d lo{ws.min.x() - 1.0, ws.min.y() - 1.0, top - 0.5};
    const Eigen::Vector3d hi{ws.max.x() + 1.0, ws.max.y() + 1.0, top};
    auto e = std::make_unique<Entity>();
    e->name = std::string(table_name);
    e->kind = EntityKind::table;
    OrientedBox slab;
    slab.pose.position = 0.5 * (lo + hi);
    slab.half_extents = 0.5 * (hi - lo);
    e->boxes.push_back(slab);
    impl->add_entity(std::move(e));
  } else {
    impl->rebuild();
  }
  return CollisionWorld(std::move(impl));
}

Result<CollisionWorld> CollisionWorld::from_environment(Environment& env, CollisionWorldOptions options) {
  options.workspace = env.workspace();
  auto world = create(std::move(options));
  if (!world) return std::move(world).error();
  for (const auto& name : env.object_names()) {
    auto obs = env.detect(name);
    if (!obs) {
      log(LogLevel::warning, "motion.collision", "object '" + name + "' not detected: " + obs.error().describe());
      continue;
    }
    if (obs->name.empty()) obs->name = name;
    if (auto r = world->add_object(*obs); !r) return std::move(r).error();
  }
  const PointCloud cloud = env.scene_points();
  if (!cloud.empty()) {
    auto stats = world->add_point_cloud("scene", cloud);
    if (!stats) return std::move(stats).error();
  }
  const EndEffectorState ee = env.end_effector();
  if (ee.holding && world->contains(*ee.holding)) {
    if (auto r = world->attach(*ee.holding, ee.pose); !r) return std::move(r).error();
  }
  return world;
}

Result<void> CollisionWorld::add_box(std::string name, const Aabb& box) {
  if (!box.valid()) return make_error(ErrorCode::invalid_argument, "box '" + name + "' is not a valid Aabb");
  OrientedBox b;
  b.pose.position = box.center();
  // A flat or degenerate observation still blocks: give it a minimal thickness.
  b.half_extents = (0.5 * box.extent()).cwiseMax(1e-4);
  return add_box(std::move(name), b);
}

Result<void> CollisionWorld::add_box(std::string name, const OrientedBox& box) {
  if (auto r = impl_->check_new_name(name); !r) return r;
  if (!box.valid()) return make_error(ErrorCode::invalid_argument, "box '" + name + "' is not a valid oriented box");
  auto e = std::make_unique<Entity>();
  e->name = std::move(name);
  OrientedBox b = box;
  b.pose.orientation.normalize();
  e->boxes.push_back(b);
  impl_->add_entity(std::move(e));
  return ok();
}

Result<void> CollisionWorld::add_object(const ObjectObservation& object) {
  // A handle standing out of a front facing along x or y (a drawer's bar):
  // the body's box ends at the face and what stands out of it gets its own
  // box, so the jaws pinching one drawer's bar may pass in front of the
  // face of the drawer below (the whole box would reach out to the bar).
  const auto h = front_handle_of(object.points.points, object.normal);
  const int axis = !h ? -1 : std::abs(h->normal.x()) > 0.999 ? 0 : std::abs(h->normal.y()) > 0.999 ? 1 : -1;
  if (axis < 0 || !object.aabb.valid()) return add_box(object.name, object.aabb);
  // The face's own points scatter a little about it: the body takes them.
  const double cut = h->face + 0.0025;
  const double sign = h->normal[axis] > 0 ? 1.0 : -1.0;
  Aabb body = object.aabb;
  std::vector<Eigen::Vector3d> out;
  for (const auto& p : object.points.points)
    if (p.allFinite() && p.head<2>().dot(h->normal.head<2>()) > cut) out.push_back(p);
  if (sign > 0) body.max[axis] = std::clamp(cut, body.min[axis], body.max[axis]);
  else body.min[axis] = std::clamp(-cut, body.min[axis], body.max[axis]);
  const Aabb part = Aabb::of(out);
  if (!part.valid()) return add_box(object.name, object.aabb);
  if (auto r = impl_->check_new_name(object.name); !r) return r;
  auto e = std::make_unique<Entity>();
  e->name = object.name;
  for (const Aabb& b : {body, part}) {
    OrientedBox o;
    o.pose.position = b.center();
    o.half_extents = (0.5 * b.extent()).cwiseMax(1e-4);
    e->boxes.push_back(o);
  }
  impl_->add_entity(std::move(e));
  return ok();
}

Result<PointCloudStats> CollisionWorld::add_point_cloud(std::string name, const PointCloud& cloud) {
  if (auto r = impl_->check_new_name(name); !r) return std::move(r).error();
  const auto& opt = impl_->options;
  PointCloudStats stats;
  std::vector<Aabb> object_boxes;
  for (const auto& e : impl_->entities)
    if (e->kind == EntityKind::box)
      for (const auto& b : e->boxes) {
        Aabb a = b.bounds();
        a.min.array() -= opt.object_point_tolerance;
        a.max.array() += opt.object_point_tolerance;
        object_boxes.push_back(a);
      }

  struct KeyHash {
    std::size_t operator()(const std::array<std::int64_t, 3>& k) const noexcept {
      return static_cast<std::size_t>(k[0] * 73856093LL ^ k[1] * 19349663LL ^ k[2] * 83492791LL);
    }
  };
  std::unordered_set<std::array<std::int64_t, 3>, KeyHash> keys;
  // Points further than this from the workspace cannot matter to any reachable gripper pose.
  const double reach = opt.gripper.reach_radius() + 1.0;
  for (const auto& p : cloud.points) {
    if (!p.allFinite()) {
      ++stats.dropped_non_finite;
      continue;
    }
    if (!opt.workspace.contains(p, reach)) {
      ++stats.dropped_non_finite;  // far-away outliers count as unusable readings
      continue;
    }
    if (opt.table_height && p.z() <= *opt.table_height + opt.table_point_tolerance) {
      ++stats.dropped_table;
      continue;
    }
    if (std::any_of(object_boxes.begin(), object_boxes.end(), [&](const Aabb& a) { return a.contains(p); })) {
      ++stats.dropped_in_objects;
      continue;
    }
    keys.insert({static_cast<std::int64_t>(std::floor(p.x() / opt.voxel_size)),
                 static_cast<std::int64_t>(std::floor(p.y() / opt.voxel_size)),
                 static_cast<std::int64_t>(std::floor(p.z() / opt.voxel_size))});
  }
  // Sort by (y, z, x) so runs of voxels along x are adjacent, then merge each
  // run into one box: the same occupied volume with fewer tree leaves.
  std::vector<std::array<std::int64_t, 3>> sorted(keys.begin(), keys.end());
  std::sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) {
    return std::tie(a[1], a[2], a[0]) < std::tie(b[1], b[2], b[0]);
  });

  auto e = std::make_unique<Entity>();
  e->name = std::move(name);
  e->kind = EntityKind::cloud;
  const double v = opt.voxel_size;
  for (std::size_t i = 0; i < sorted.size();) {
    std::size_t j = i + 1;
    while (j < sorted.size() && sorted[j][1] == sorted[i][1] && sorted[j][2] == sorted[i][2] &&
           sorted[j][0] == sorted[j - 1][0] + 1)
      ++j;
    const double x0 = static_cast<double>(sorted[i][0]) * v;
    const double x1 = static_cast<double>(sorted[j - 1][0] + 1) * v;
    OrientedBox b;
    b.pose.position = {0.5 * (x0 + x1), (static_cast<double>(sorted[i][1]) + 0.5) * v,
                       (static_cast<double>(sorted[i][2]) + 0.5) * v};
    b.half_extents = {0.5 * (x1 - x0), 0.5 * v, 0.5 * v};
    e->boxes.push_back(b);
    i = j;
  }
  stats.voxels = sorted.size();
  stats.boxes = e->boxes.size();
  impl_->add_entity(std::move(e));
  return stats;
}

Result<void> CollisionWorld::remove(std::string_view name) {
  auto& es = impl_->entities;
  const auto it = std::find_if(es.begin(), es.end(), [&](const auto& e) { return e->name == name; });
  if (it == es.end()) {
    if (impl_->held && impl_->held->name == name) {
      impl_->held.reset();
      impl_->held_relative.clear();
      return ok();
    }
    return make_error(ErrorCode::not_found, "no collision entity '" + std::string(name) + "'");
  }
  es.erase(it);
  impl_->rebuild();
  return ok();
}

bool CollisionWorld::contains(std::string_view name) const {
  return impl_->find(name) != nullptr || (impl_->held && impl_->held->name == name);
}

std::vector<std::string> CollisionWorld::entity_names() const {
  std::vector<std::string> names;
  for (const auto& e : impl_->entities) names.push_back(e->name);
  if (impl_->held) names.push_back(impl_->held->name);
  return names;
}

Result<void> CollisionWorld::attach(std::string_view name, const Pose& gripper_pose) {
  if (impl_->held)
    return make_error(ErrorCode::invalid_argument,
                      "already holding '" + impl_->held->name + "'; detach it before attaching '" +
                          std::string(name) + "'");
  if (!gripper_pose.is_finite() || !motion_detail::is_unit(gripper_pose.orientation))
    return make_error(ErrorCode::invalid_argument, "attach: gripper pose must be finite with a unit quaternion");
  auto& es = impl_->entities;
  const auto it = std::find_if(es.begin(), es.end(), [&](const auto& e) { return e->name == name; });
  if (it == es.end()) return make_error(ErrorCode::not_found, "no collision entity '" + std::string(name) + "'");
  if ((*it)->kind != EntityKind::box)
    return make_error(ErrorCode::invalid_argument,
                      "only a box object can be held, not '" + std::string(name) + "'");
  std::unique_ptr<Entity> e = std::move(*it);
  es.erase(it);
  e->objects.clear();  // the held object is a query shape now, not a tree member
  const Eigen::Isometry3d inv = motion_detail::to_isometry(gripper_pose).inverse();
  impl_->held_relative.clear();
  impl_->held_radius = 0.0;
  for (const auto& b : e->boxes) {
    const Eigen::Isometry3d rel = inv * motion_detail::to_isometry(b.pose);
    impl_->held_relative.push_back(rel);
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner{(c & 1) ? b.half_extents.x() : -b.half_extents.x(),
                                   (c & 2) ? b.half_extents.y() : -b.half_extents.y(),
                                   (c & 4) ? b.half_extents.z() : -b.half_extents.z()};
      impl_->held_radius = std::max(impl_->held_radius, (rel * corner).norm());
    }
  }
  impl_->held = std::move(e);
  impl_->rebuild();
  return ok();
}

Result<void> CollisionWorld::detach(const Pose& gripper_pose) {
  if (!impl_->held) return make_error(ErrorCode::not_found, "detach: nothing is held");
  if (!gripper_pose.is_finite() || !motion_detail::is_unit(gripper_pose.orientation))
    return make_error(ErrorCode::invalid_argument, "detach: gripper pose must be finite with a unit quaternion");
  std::unique_ptr<Entity> e = std::move(impl_->held);
  const Eigen::Isometry3d t = motion_detail::to_isometry(gripper_pose);
  for (std::size_t i = 0; i < e->boxes.size(); ++i)
    e->boxes[i].pose = motion_detail::from_isometry(t * impl_->held_relative[i]);
  impl_->held_relative.clear();
  impl_->held_radius = 0.0;
  impl_->add_entity(std::move(e));
  return ok();
}

std::optional<std::string> CollisionWorld::held() const {
  if (!impl_->held) return std::nullopt;
  return impl_->held->name;
}

Result<void> CollisionWorld::allow_contact(std::string_view name) {
  Entity* e = impl_->find(name);
  if (e == nullptr) {
    if (impl_->held && impl_->held->name == name) {
      impl_->held->allowed = true;  // no effect while held; kept once it is released
      return ok();
    }
    return make_error(ErrorCode::not_found, "allow_contact: no collision entity '" + std::string(name) + "'");
  }
  e->allowed = true;
  return ok();
}

void CollisionWorld::disallow_contact(std::string_view name) {
  if (Entity* e = impl_->find(name)) e->allowed = false;
  if (impl_->held && impl_->held->name == name) impl_->held->allowed = false;
}

void CollisionWorld::clear_allowed_contacts() {
  for (auto& e : impl_->entities) e->allowed = false;
  if (impl_->held) impl_->held->allowed = false;
}

std::vector<std::string> CollisionWorld::allowed_contacts() const {
  std::vector<std::string> names;
  for (const auto& e : impl_->entities)
    if (e->allowed) names.push_back(e->name);
  return names;
}

std::optional<std::string> CollisionWorld::first_collision(const Pose& tcp, double opening_min,
                                                           double opening_max, SegmentCheck check) const {
  if (!tcp.is_finite()) return std::string(invalid_pose_name);  // never guess about NaN: report it as blocked
  auto shapes = impl_->shapes(opening_min, opening_max, impl_->inflation(check));
  if (const Entity* e = impl_->query(shapes, tcp)) return e->name;
  return std::nullopt;
}

std::optional<std::string> CollisionWorld::first_collision_of_links(
    const std::vector<std::vector<CollisionShape>>& link_shapes, const std::vector<Eigen::Isometry3d>& link_poses,
    SegmentCheck check) const {
  const double margin = impl_->inflation(check);
  const std::size_t n = std::min(link_shapes.size(), link_poses.size());
  for (std::size_t i = 0; i < n; ++i)
    for (const auto& c : link_shapes[i]) {
      std::shared_ptr<fcl::CollisionGeometryd> geom;
      Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
      switch (c.kind) {
        case CollisionShape::Kind::sphere:
          geom = std::make_shared<fcl::Sphered>(c.radius + margin);
          local.translation() = c.a;
          break;
        case CollisionShape::Kind::box:
          geom = std::make_shared<fcl::Boxd>(2.0 * (c.half_extents.array() + margin).matrix());
          local.linear() = c.orientation.normalized().toRotationMatrix();
          local.translation() = c.a;
          break;
        case CollisionShape::Kind::capsule: {
          const Eigen::Vector3d d = c.b - c.a;
          geom = std::make_shared<fcl::Capsuled>(c.radius + margin, d.norm());
          local.translation() = 0.5 * (c.a + c.b);
          if (d.norm() > 1e-12)
            local.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), d.normalized()).toRotationMatrix();
          break;
        }
      }
      fcl::CollisionObjectd object(geom, link_poses[i] * local);
      object.computeAABB();
      QueryData data;
      impl_->manager->collide(&object, &data, collide_callback);
      if (data.hit != nullptr) return data.hit->name;
    }
  return std::nullopt;
}

std::size_t CollisionWorld::segment_samples(const Pose& from, const Pose& to, SegmentCheck check) const {
  // No gripper point may move more than the check's spacing between samples: a point
  // at distance r from the TCP moves at most |dp| + r * dtheta over the segment.
  const double radius = std::max(impl_->options.gripper.reach_radius(), impl_->held_radius);
  const double travel = (to.position - from.position).norm() +
                        radius * motion_detail::rotation_angle(from.orientation, to.orientation);
  const double steps = std::ceil(travel / impl_->spacing(check));
  if (!std::isfinite(steps)) return 2;
  return static_cast<std::size_t>(std::max(1.0, std::min(steps, 1e7))) + 1;
}

std::optional<SegmentCollision> CollisionWorld::first_collision_on_segment(const Pose& from, const Pose& to,
                                                                           double opening_from,
                                                                           double opening_to,
                                                                           SegmentCheck check) const {
  if (!from.is_finite() || !to.is_finite()) return SegmentCollision{0.0, std::string(invalid_pose_name)};
  const double lo = std::min(opening_from, opening_to);
  const double hi = std::max(opening_from, opening_to);
  auto shapes = impl_->shapes(lo, hi, impl_->inflation(check));
  if (impl_->sweep_is_free(shapes, from, to, impl_->sweep_radius())) return std::nullopt;
  const std::size_t n = segment_samples(from, to, check);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / static_cast<double>(n - 1);
    if (const Entity* e = impl_->query(shapes, motion_detail::interpolate(from, to, t)))
      return SegmentCollision{t, e->name};
  }
  return std::nullopt;
}

bool CollisionWorld::is_segment_free(const Pose& from, const Pose& to, double opening_from, double opening_to,
                                     SegmentCheck check) const {
  if (!from.is_finite() || !to.is_finite()) return false;
  auto shapes = impl_->shapes(std::min(opening_from, opening_to), std::max(opening_from, opening_to),
                              impl_->inflation(check));
  if (impl_->sweep_is_free(shapes, from, to, impl_->sweep_radius())) return true;
  const std::size_t n = segment_samples(from, to, check);
  const auto blocked = [&](std::size_t i) {
    return impl_->query(shapes, motion_detail::interpolate(from, to, double(i) / double(n - 1))) != nullptr;
  };
  // Same samples as first_collision_on_segment, coarse to fine: a blocked
  // motion is usually found after a few checks instead of half of them.
  if (blocked(n - 1) || blocked(0)) return false;
  std::vector<std::pair<std::size_t, std::size_t>> level{{0, n - 1}}, next;
  while (!level.empty()) {
    next.clear();
    for (const auto& [lo, hi] : level) {
      if (hi - lo < 2) continue;
      const std::size_t mid = lo + (hi - lo) / 2;
      if (blocked(mid)) return false;
      next.emplace_back(lo, mid);
      next.emplace_back(mid, hi);
    }
    level.swap(next);
  }
  return true;
}

const CollisionWorldOptions& CollisionWorld::options() const { return impl_->options; }

}  // namespace vireskill
