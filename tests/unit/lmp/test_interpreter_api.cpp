// The interpreter's public API: program cache (thread-safe), name checks,
// budgets, Value helpers and the index helpers hosts use.

#include <catch2/catch.hpp>

#include <atomic>
#include <thread>

#include "fake_host.hpp"

using namespace lmp_test;

TEST_CASE("cache: one compile per source text, shared program", "[lmp][cache]") {
  ProgramCache cache(4);
  auto a = cache.get("ret_val = 1");
  auto b = cache.get("ret_val = 1");
  REQUIRE(a);
  REQUIRE(b);
  CHECK(a->get() == b->get());
  CHECK(cache.hits() == 1);
  CHECK(cache.misses() == 1);
  CHECK_FALSE(cache.get("x = (").ok());  // failures are reported, not cached
  CHECK(cache.size() == 1);
  for (int i = 0; i < 10; ++i) REQUIRE(cache.get("ret_val = " + std::to_string(i)));
  CHECK(cache.size() == 4);  // oldest evicted
  cache.clear();
  CHECK(cache.size() == 0);
}

TEST_CASE("cache: concurrent runs of one cached program", "[lmp][cache]") {
  ProgramCache cache;
  Globals globals;
  REQUIRE(globals.set("base", Value(10)));
  const std::string src = "t = base\nfor i in range(100):\n    t += i\nret_val = t";
  std::atomic<int> good{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&] {
      for (int k = 0; k < 50; ++k) {
        auto r = run_source(cache, src, globals);
        if (r && r->result.as_int() == 10 + 4950) ++good;
      }
    });
  for (auto& t : threads) t.join();
  CHECK(good == 200);
  CHECK(cache.size() == 1);
}

TEST_CASE("names are checked against the globals before running", "[lmp][names]") {
  auto p = compile("x = 1\nif x:\n    detect('cup')\n");
  REQUIRE(p);
  Globals none;
  auto missing = check_names(**p, none);
  REQUIRE_FALSE(missing);
  CHECK(missing.error().code == ErrorCode::code_error);
  CHECK(missing.error().message.find("line 3, column 5: name 'detect' is not defined") == 0);
  Globals with;
  int calls = 0;
  REQUIRE(with.set_function("detect", [&](const CallArgs&) -> Result<Value> {
    ++calls;
    return Value();
  }));
  CHECK(check_names(**p, with).ok());
  REQUIRE(run(**p, with));
  CHECK(calls == 1);
  // A program that fails the name check runs nothing.
  auto p2 = compile("detect('a')\nundefined_thing()\n");
  REQUIRE(p2);
  CHECK_FALSE(run(**p2, with).ok());
  CHECK(calls == 1);
}

TEST_CASE("a program may shadow a global, and read it before", "[lmp][names]") {
  Globals g;
  REQUIRE(g.set("ret_val", Value("default")));
  auto p = compile("before = ret_val\nret_val = 5\n");
  REQUIRE(p);
  auto r = run(**p, g);
  REQUIRE(r);
  CHECK(r->variable("before")->as_string() == "default");
  CHECK(r->result.as_int() == 5);
  CHECK(g.find("ret_val")->as_string() == "default");  // globals are not modified by a run
}

TEST_CASE("budgets are configurable", "[lmp][budgets]") {
  Globals g;
  auto p = compile("s = ''\nfor i in range(50):\n    s = s + 'x'\n");
  REQUIRE(p);
  RunOptions tight;
  tight.budgets.max_loop_iterations = 10;
  auto r = run(**p, g, tight);
  REQUIRE_FALSE(r);
  CHECK(r.error().message.find("loop budget exceeded") != std::string::npos);
  RunOptions small_memory;
  small_memory.budgets.max_memory_bytes = 100;
  r = run(**p, g, small_memory);
  REQUIRE_FALSE(r);
  CHECK(r.error().message.find("memory budget exceeded") != std::string::npos);
  RunOptions few_steps;
  few_steps.budgets.max_steps = 20;
  r = run(**p, g, few_steps);
  REQUIRE_FALSE(r);
  CHECK(r.error().message.find("step budget exceeded") != std::string::npos);
  REQUIRE(run(**p, g));
  Budgets short_source;
  short_source.max_source_bytes = 5;
  CHECK_FALSE(compile("x = 12345", short_source).ok());
}

TEST_CASE("print log is capped", "[lmp][budgets]") {
  Globals g;
  RunOptions o;
  o.budgets.max_print_lines = 3;
  auto p = compile("for i in range(10):\n    print(i)\n");
  REQUIRE(p);
  auto r = run(**p, g, o);
  REQUIRE(r);
  REQUIRE(r->printed.size() == 4);
  CHECK(r->printed[2] == "2");
  CHECK(r->printed[3].find("truncated") != std::string::npos);
}

TEST_CASE("custom result variable", "[lmp][api]") {
  Globals g;
  RunOptions o;
  o.result_variable = "answer";
  auto p = compile("answer = [1, 2]\nret_val = 0\n");
  REQUIRE(p);
  auto r = run(**p, g, o);
  REQUIRE(r);
  CHECK(r->result_assigned);
  CHECK(r->result.repr() == "[1, 2]");
}

TEST_CASE("Value: construction, equality, repr", "[lmp][value]") {
  CHECK(Value(1) == Value(1.0));
  CHECK(Value(true) == Value(1));
  CHECK_FALSE(Value("1") == Value(1));
  CHECK(Value::tuple({1, "a"}).repr() == "(1, 'a')");
  CHECK(Value::tuple({1}).repr() == "(1,)");
  CHECK(Value::list({Value(), false, 2.5}).repr() == "[None, False, 2.5]");
  CHECK(Value::dict({{"k", 1}, {"k", 2}}).repr() == "{'k': 2}");
  CHECK(Value::array({1, 2.5}).repr() == "array([1.0, 2.5])");
  CHECK(Value::array({1, 2.5}).str() == "[1.0, 2.5]");
  CHECK(Value("it's").repr() == "\"it's\"");
  CHECK(Value(-0.0).repr() == "-0.0");
  CHECK(Value(1e22).repr() == "1e+22");
  CHECK(Value(123456789012345.6).repr() == "123456789012345.6");
  CHECK(Value(0.0001).repr() == "0.0001");
  CHECK(Value::range(0, 3).repr() == "range(0, 3)");
  CHECK(kind_name(ValueKind::array) == "ndarray");
}

TEST_CASE("index helpers resolve parts like numpy, rounding and clamping floats", "[lmp][value]") {
  auto parts = split_index(Value::tuple({Value(2.5), Value::slice(Value(), Value(-1), Value()), Value(9)}));
  REQUIRE(parts);
  REQUIRE(parts->size() == 3);
  auto x = resolve_index((*parts)[0], 8);
  REQUIRE(x);
  CHECK(x->start == 2);  // half to even
  auto y = resolve_index((*parts)[1], 8);
  REQUIRE(y);
  CHECK(y->start == 0);
  CHECK(y->stop == 7);
  auto z = resolve_index((*parts)[2], 8);
  REQUIRE(z);
  CHECK(z->start == 7);  // clamped
  auto strict = resolve_index((*parts)[2], 8, IndexResolution{false, false});
  CHECK_FALSE(strict.ok());
  CHECK_FALSE(split_index(Value("x")).ok());
  IndexPart zero_step{IndexPart::Kind::slice, {}, Value(), Value(), Value(0)};
  CHECK_FALSE(resolve_index(zero_step, 8).ok());
}

TEST_CASE("compile errors from nested f-strings point into the line", "[lmp][errors]") {
  auto p = compile("name = 'x'\nmsg = f'value {name.upper(} end'\n");
  REQUIRE_FALSE(p);
  CHECK(p.error().code == ErrorCode::code_error);
  CHECK(p.error().message.find("line 2") == 0);
}

TEST_CASE("array broadcasting against empty operands (found by the fuzzer)", "[lmp][value]") {
  Globals g;
  auto p = compile("p = np.array([3.0])\nq = -p * 2 + ()\nr = np.array([1, 2]) * []\n");
  REQUIRE(p);
  auto r = run(**p, g);
  REQUIRE_FALSE(r);  // (2,) * (0,) cannot broadcast
  CHECK(r.error().message.find("line 3") == 0);
  auto p2 = compile("p = np.array([3.0])\nret_val = (-p * 2 + ()).tolist()\n");
  REQUIRE(p2);
  auto r2 = run(**p2, g);
  REQUIRE(r2);
  CHECK(r2->result.repr() == "[]");
}
