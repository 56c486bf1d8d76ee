// Fuzz target for the LMP parser + interpreter: any byte string must compile
// to a Program or a code_error, and any Program must run to a result or an
// Error within small budgets — never crash, hang, leak or throw.
//
// With clang this is a libFuzzer target; with other compilers the same entry
// point is driven by replay_main.cpp (the seeds and seeded mutations of them).

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "vireskill/lmp/interpreter.hpp"

namespace {

using namespace vireskill;
using namespace vireskill::lmp;

class FuzzMap final : public HostObject {
 public:
  std::string type_name() const override { return "voxel map"; }
  Result<void> set_item(const Value& key, const Value&, CallContext&) override {
    auto parts = split_index(key);
    if (!parts) return std::move(parts).error();
    for (const auto& p : *parts) {
      auto r = resolve_index(p, 16);
      if (!r) return std::move(r).error();
    }
    return ok();
  }
  Result<Value> get_item(const Value& key, CallContext&) override {
    auto parts = split_index(key);
    if (!parts) return std::move(parts).error();
    return Value(0.0);
  }
  Result<Value> get_attr(std::string_view name, CallContext& ctx) override {
    if (name == "shape") return Value::tuple({16, 16, 16});
    if (name == "aabb") return Value::tuple({Value::tuple({1, 2, 3}), Value::tuple({4, 5, 6})});
    if (name == "position") return Value::array({2.5, 3.5, 4.5});
    return HostObject::get_attr(name, ctx);
  }
  Result<std::int64_t> length(CallContext&) override { return 16; }
  Result<std::vector<Value>> iterate(CallContext&) override { return std::vector<Value>{Value(1), Value(2)}; }
};

const Globals& fuzz_globals() {
  static const Globals g = [] {
    Globals globals;
    auto map = std::make_shared<FuzzMap>();
    (void)globals.set("m", Value(std::shared_ptr<HostObject>(map)));
    (void)globals.set("objects", Value::list({Value("blue block"), Value("mug")}));
    (void)globals.set_function("get_empty_affordance_map", [map](const CallArgs&) -> Result<Value> {
      return Value(std::shared_ptr<HostObject>(map));
    });
    (void)globals.set_function("parse_query_obj", [map](const CallArgs& a) -> Result<Value> {
      auto r = a.expect("parse_query_obj", 1, 1);
      if (!r) return std::move(r).error();
      return Value(std::shared_ptr<HostObject>(map));
    });
    (void)globals.set_function("execute", [](const CallArgs&) -> Result<Value> { return Value(); });
    return globals;
  }();
  return g;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view source(reinterpret_cast<const char*>(data), size);
  Budgets budgets;
  budgets.max_steps = 20'000;
  budgets.max_loop_iterations = 2'000;
  budgets.max_memory_bytes = 1u << 20;
  auto program = compile(source, budgets);
  if (!program) {
    // Compile errors are always code_error with a non-empty message.
    if (program.error().code != ErrorCode::code_error || program.error().message.empty()) __builtin_trap();
    return 0;
  }
  RunOptions options;
  options.budgets = budgets;
  auto result = run(**program, fuzz_globals(), options);
  if (result) {
    (void)result->result.repr();  // printing must be safe for every value
  } else if (result.error().message.empty()) {
    __builtin_trap();
  }
  return 0;
}
