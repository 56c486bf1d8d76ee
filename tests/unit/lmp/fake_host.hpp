#pragma once
// A small fake of the VoxPoser surface for interpreter tests: a dense voxel
// grid host object, object observations, and recording host functions. It
// is deliberately tiny (8^3 maps) so expected results are easy to state.

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "vireskill/lmp/interpreter.hpp"
#include "vireskill/lmp/value.hpp"

namespace lmp_test {

using namespace vireskill;
using namespace vireskill::lmp;

class FakeGrid final : public HostObject {
 public:
  explicit FakeGrid(int size, double fill = 0.0) : n(size), cells(static_cast<std::size_t>(size * size * size), fill) {}
  int n;
  std::vector<double> cells;
  int set_calls = 0;

  double at(int x, int y, int z) const { return cells[index(x, y, z)]; }
  double sum() const {
    double s = 0;
    for (double c : cells) s += c;
    return s;
  }
  std::size_t index(int x, int y, int z) const {
    return static_cast<std::size_t>((x * n + y) * n + z);
  }

  std::string type_name() const override { return "voxel map"; }
  Result<Value> get_attr(std::string_view name, CallContext& ctx) override {
    if (name == "shape") return Value::tuple({Value(n), Value(n), Value(n)});
    return HostObject::get_attr(name, ctx);
  }
  Result<std::int64_t> length(CallContext&) override { return n; }

  Result<void> set_item(const Value& key, const Value& value, CallContext&) override {
    ++set_calls;
    auto ranges = resolve(key);
    if (!ranges) return std::move(ranges).error();
    if (!value.is_number())
      return make_error(ErrorCode::code_error, "voxel map values must be numbers, not " + std::string(value.type_name()));
    const auto& r = *ranges;
    for (auto x = r[0].start; x < r[0].stop; x += r[0].step)
      for (auto y = r[1].start; y < r[1].stop; y += r[1].step)
        for (auto z = r[2].start; z < r[2].stop; z += r[2].step)
          cells[index(static_cast<int>(x), static_cast<int>(y), static_cast<int>(z))] = value.as_double();
    return ok();
  }
  Result<Value> get_item(const Value& key, CallContext&) override {
    auto ranges = resolve(key);
    if (!ranges) return std::move(ranges).error();
    const auto& r = *ranges;
    if (r[0].stop - r[0].start != 1 || r[1].stop - r[1].start != 1 || r[2].stop - r[2].start != 1)
      return make_error(ErrorCode::code_error, "reading a block of a voxel map is not supported in the fake");
    return Value(at(static_cast<int>(r[0].start), static_cast<int>(r[1].start), static_cast<int>(r[2].start)));
  }

 private:
  Result<std::array<IndexRange, 3>> resolve(const Value& key) const {
    auto parts = split_index(key);
    if (!parts) return std::move(parts).error();
    if (parts->size() != 3)
      return make_error(ErrorCode::code_error, "voxel maps take 3 indices (x, y, z), got " + std::to_string(parts->size()));
    std::array<IndexRange, 3> out;
    for (std::size_t i = 0; i < 3; ++i) {
      auto r = resolve_index((*parts)[i], n);
      if (!r) return std::move(r).error();
      if (r->step < 0) return make_error(ErrorCode::code_error, "negative steps are not supported on voxel maps");
      out[i] = *r;
    }
    return out;
  }
};

class FakeObject final : public HostObject {
 public:
  FakeObject(std::string name_, std::array<int, 3> lo, std::array<int, 3> hi) : name(std::move(name_)), aabb_lo(lo), aabb_hi(hi) {}
  std::string name;
  std::array<int, 3> aabb_lo, aabb_hi;

  std::string type_name() const override { return "object observation"; }
  std::string repr() const override { return "<object '" + name + "'>"; }
  Result<Value> get_attr(std::string_view attr, CallContext& ctx) override {
    if (attr == "name") return Value(name);
    if (attr == "aabb")
      return Value::tuple({Value::tuple({aabb_lo[0], aabb_lo[1], aabb_lo[2]}),
                           Value::tuple({aabb_hi[0], aabb_hi[1], aabb_hi[2]})});
    if (attr == "position")
      return Value::array({(aabb_lo[0] + aabb_hi[0]) / 2.0, (aabb_lo[1] + aabb_hi[1]) / 2.0,
                           (aabb_lo[2] + aabb_hi[2]) / 2.0});
    if (attr == "normal") return Value::array({0.0, 0.0, 1.0});
    return HostObject::get_attr(attr, ctx);
  }
};

/// A fresh environment: maps, objects, helpers; `calls` records host calls.
struct FakeScene {
  int map_size = 8;
  std::map<std::string, std::shared_ptr<FakeObject>> objects;
  std::vector<std::shared_ptr<FakeGrid>> maps;  // every map handed out, in order
  std::vector<std::string> calls;
  Value last_execute_affordance;
  std::map<std::string, Value> execute_kwargs;
  Globals globals;

  FakeScene() {
    objects["blue block"] = std::make_shared<FakeObject>("blue block", std::array{1, 1, 0}, std::array{3, 3, 2});
    objects["red block"] = std::make_shared<FakeObject>("red block", std::array{5, 5, 0}, std::array{6, 6, 1});
    objects["gripper"] = std::make_shared<FakeObject>("gripper", std::array{4, 4, 6}, std::array{4, 4, 6});
    auto add = [&](const char* name, NativeFunction f) { (void)globals.set_function(name, std::move(f)); };
    auto empty_map = [this](double fill) {
      return [this, fill](const CallArgs& a) -> Result<Value> {
        auto r = a.expect("get_empty_map", 0, 0);
        if (!r) return std::move(r).error();
        auto g = std::make_shared<FakeGrid>(map_size, fill);
        maps.push_back(g);
        calls.push_back("get_empty_map");
        return Value(std::shared_ptr<HostObject>(g));
      };
    };
    add("get_empty_affordance_map", empty_map(0.0));
    add("get_empty_avoidance_map", empty_map(0.0));
    add("get_empty_velocity_map", empty_map(1.0));
    add("parse_query_obj", [this](const CallArgs& a) -> Result<Value> {
      auto r = a.expect("parse_query_obj", 1, 1);
      if (!r) return std::move(r).error();
      if (a.positional[0].kind() != ValueKind::string)
        return make_error(ErrorCode::code_error, "parse_query_obj() needs a string");
      calls.push_back("parse_query_obj:" + a.positional[0].as_string());
      auto it = objects.find(a.positional[0].as_string());
      if (it == objects.end())
        return make_error(ErrorCode::not_found, "no object matches '" + a.positional[0].as_string() + "'");
      return Value(std::shared_ptr<HostObject>(it->second));
    });
    add("cm2index", [this](const CallArgs& a) -> Result<Value> {
      auto r = a.expect("cm2index", 2, 2);
      if (!r) return std::move(r).error();
      // 8 voxels over 80 cm: 10 cm per voxel.
      return Value(static_cast<std::int64_t>(a.positional[0].as_double() / 10.0));
    });
    add("execute", [this](const CallArgs& a) -> Result<Value> {
      auto r = a.expect("execute", 1, 2, {"affordance_map", "avoidance_map", "rotation_map", "velocity_map", "gripper_map"});
      if (!r) return std::move(r).error();
      calls.push_back("execute");
      if (a.positional.size() == 2) last_execute_affordance = a.positional[1];
      for (const auto& k : a.keywords) execute_kwargs[std::string(k.name)] = k.value;
      return Value();
    });
    add("reset_to_default_pose", [this](const CallArgs&) -> Result<Value> {
      calls.push_back("reset_to_default_pose");
      return Value();
    });
    (void)globals.set("objects", Value::list({Value("blue block"), Value("red block")}));
  }
};

}  // namespace lmp_test
