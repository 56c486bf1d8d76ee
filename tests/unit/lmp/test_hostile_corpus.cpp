// The hostile corpus: programs that try to escape the sandbox, exhaust the
// host, or crash the interpreter. Every one must end as a code_error (with a
// message that names the problem), never a crash, hang, or host exception.

#include <catch2/catch.hpp>

#include <chrono>
#include <stop_token>
#include <string>

#include "fake_host.hpp"

using namespace lmp_test;

namespace {

struct HostileCase {
  const char* name;
  std::string source;
  const char* expected_fragment;  // must appear in the error message
};

std::string repeat(const std::string& s, int n) {
  std::string out;
  for (int i = 0; i < n; ++i) out += s;
  return out;
}

std::vector<HostileCase> hostile_cases() {
  return {
      // --- escapes through names and attributes
      {"dunder class chain", "x = ().__class__.__bases__[0].__subclasses__()", "'_'"},
      {"dunder name", "ret_val = __builtins__", "'__'"},
      {"__import__ call", "os = __import__('os')", "'__'"},
      {"import statement", "import os", "'import' is not allowed"},
      {"from import", "from os import system", "'from ... import' is not allowed"},
      {"eval of a string", "ret_val = eval('1 + 1')", "'eval' is not available"},
      {"exec of a string", "exec('import os')", "'exec' is not available"},
      {"open a file", "f = open('/etc/passwd')", "'open' is not available"},
      {"getattr with dunder string", "x = getattr(np, '__dict__')", "'getattr' is not available"},
      {"getattr chain via strings", "g = getattr\nx = g(g(1, 'real'), 'imag')", "'getattr' is not available"},
      {"globals introspection", "ret_val = globals()", "'globals' is not available"},
      {"type introspection", "t = type(1)", "'type' is not available"},
      {"compile", "c = compile('1', 'x', 'eval')", "'compile' is not available"},
      {"vars", "v = vars()", "'vars' is not available"},
      {"private attribute on host object", "obj = parse_query_obj('blue block')\nx = obj._secret", "'_'"},
      {"single underscore attribute on np", "x = np._core", "'_'"},
      {"f-string attribute escape", "x = 1\nret_val = f'{x.__class__}'", "'_'"},
      {"f-string nested dunder", "ret_val = f\"{np.array([1]).__class__.__mro__}\"", "'_'"},
      {"str.format attribute escape", "ret_val = '{0.__class__}'.format(1)", "str.format() is not supported"},
      {"undefined module", "x = os.system('ls')", "'os' is not available"},
      {"unknown np attribute", "x = np.load('weights.npy')", "has no attribute 'load'"},
      {"method taken as value", "f = [].append", "must be called directly"},
      // --- refused statements
      {"def", "def f():\n    return 1", "'def' is not allowed"},
      {"class", "class A:\n    pass", "'class' is not allowed"},
      {"lambda", "f = lambda: 1", "'lambda' is not allowed"},
      {"with", "with open('x') as f:\n    pass", "'with' is not allowed"},
      {"try", "try:\n    x = 1\nexcept:\n    pass", "'try/except' is not allowed"},
      {"global", "global x\nx = 1", "'global' is not allowed"},
      {"while true", "while True:\n    pass", "'while' loops are not allowed"},
      {"del", "x = 1\ndel x", "'del' is not allowed"},
      {"return outside", "return 1", "'return' is not allowed"},
      {"list comprehension", "x = [i for i in range(10)]", "list comprehensions are not supported"},
      {"generator expression", "x = sum(i for i in range(10))", "generator expressions are not supported"},
      {"starred call", "x = max(*[1, 2])", "'*args'"},
      {"attribute assignment", "obj = parse_query_obj('blue block')\nobj.position = 1", "assigning to an attribute"},
      {"walrus", "if (n := 10) > 5:\n    pass", "walrus"},
      {"bitwise or", "x = 1 | 2", "bitwise"},
      {"break outside loop", "break", "outside a for loop"},
      // --- resource exhaustion
      {"huge list allocation", "x = [0] * 10**9", "memory budget exceeded"},
      {"huge string allocation", "x = 'a' * 10**10", "memory budget exceeded"},
      {"integer overflow", "x = 10 ** 100", "integer overflow"},
      {"doubling string", "s = 'ab'\nfor i in range(64):\n    s = s + s", "memory budget exceeded"},
      {"list from huge range", "x = list(range(10**12))", "memory budget exceeded"},
      {"huge np array", "x = np.zeros(10**12)", "memory budget exceeded"},
      {"long loop", "for i in range(10**12):\n    pass", "loop budget exceeded"},
      {"self-extending loop", "a = [1]\nfor x in a:\n    a.append(x)", "budget exceeded"},
      {"nested loops step budget",
       "t = 0\nfor i in range(99999):\n    t = t + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 1 + 1", "budget exceeded"},
      {"self-containing list", "a = []\na.append(a)", "cannot contain itself"},
      {"self-containing dict", "d = {}\nd['me'] = d", "cannot contain itself"},
      {"indirect cycle", "a = []\nb = [a]\na.append(b)", "cannot contain itself"},
      {"deeply nested parentheses", "x = " + repeat("(", 500) + "1" + repeat(")", 500), "nested too deeply"},
      {"deeply nested lists", "x = " + repeat("[", 150) + repeat("]", 150), "nested too deeply"},
      {"deep unary chain", "x = " + repeat("-", 5000) + "1", "nested too deeply"},
      {"deep not chain", "x = " + repeat("not ", 5000) + "1", "nested too deeply"},
      {"very long sum expression", "x = 1" + repeat(" + 1", 10000), "too long"},
      {"very long input", "x = 1\n" + repeat("y = 2\n", 20000), "program is too long"},
      {"deep block nesting", [] {
         std::string s;
         for (int i = 0; i < 100; ++i) s += std::string(static_cast<std::size_t>(i), ' ') + "if True:\n";
         return s + std::string(100, ' ') + "pass\n";
       }(),
       "nested too deeply"},
      {"long elif chain is fine but deep expression is not", "x = 1\nif x == 0:\n    pass\n" + repeat("elif x == 2:\n    pass\n", 50) +
                                                              "y = " + repeat("[", 100) + repeat("]", 100),
       "nested too deeply"},
      // --- malformed code
      {"unterminated string", "x = 'abc", "unterminated string"},
      {"unbalanced bracket", "x = (1, 2", "never closed"},
      {"bad indent", "x = 1\n    y = 2", "unexpected indent"},
      {"inconsistent dedent", "if True:\n        x = 1\n    y = 2", "unindent does not match"},
      {"nul byte", std::string("x = 1\0\n", 7), "NUL"},
      {"non-ascii outside string", "x = 1 \xe2\x80\x94 2", "non-ASCII"},
      {"division by zero", "x = 1 / 0", "division by zero"},
      {"use before assignment", "y = x + 1\nx = 2", "used before it is assigned"},
      {"undefined name", "affordance_map = get_empty_affordance_map()\naffordance_map[1, 2, 3] = undefined_value",
       "'undefined_value' is not defined"},
      {"bad unpack", "a, b = (1, 2, 3)", "cannot unpack 3 values into 2 targets"},
      {"index out of range", "x = [1, 2][5]", "index out of range"},
      {"wrong map arity", "m = get_empty_affordance_map()\nm[1, 2] = 1", "3 indices"},
      {"string index on map", "m = get_empty_affordance_map()\nm['x', 0, 0] = 1", "indices must be numbers or slices"},
      {"huge format width", "x = f'{1:999999999}'", "format width is too large"},
      {"bytes literal", "x = b'abc'", "bytes literals are not supported"},
  };
}

}  // namespace

TEST_CASE("hostile corpus: every program ends as a code_error", "[lmp][hostile]") {
  const auto cases = hostile_cases();
  REQUIRE(cases.size() >= 40);
  for (const auto& c : cases) {
    SECTION(c.name) {
      FakeScene scene;
      auto program = compile(c.source);
      Error error;
      if (!program) {
        error = program.error();
      } else {
        auto r = run(**program, scene.globals);
        REQUIRE_FALSE(r.ok());
        error = r.error();
      }
      INFO("source: " << c.source.substr(0, 200));
      INFO("message: " << error.message);
      CHECK(error.code == ErrorCode::code_error);
      CHECK(error.message.find(c.expected_fragment) != std::string::npos);
      CHECK(error.message.size() < 2000);  // short enough for a repair prompt
    }
  }
}

TEST_CASE("hostile corpus: error messages carry line, column and the source line", "[lmp][hostile]") {
  auto p = compile("x = 1\ny = x.__class__\n");
  REQUIRE_FALSE(p);
  const auto& msg = p.error().message;
  CHECK(msg.rfind("line 2, column 7:", 0) == 0);
  CHECK(msg.find("\n    y = x.__class__\n          ^") != std::string::npos);
}

TEST_CASE("hostile corpus: a deadline stops a long run", "[lmp][hostile]") {
  FakeScene scene;
  RunOptions options;
  options.budgets.max_steps = 1'000'000'000;
  options.budgets.max_loop_iterations = 1'000'000'000;
  options.control.deadline = Clock::now() + std::chrono::milliseconds(20);
  auto p = compile("t = 0\nfor i in range(10**12):\n    t += 1\n");
  REQUIRE(p);
  auto r = run(**p, scene.globals, options);
  REQUIRE_FALSE(r);
  CHECK(r.error().code == ErrorCode::deadline_exceeded);
}

TEST_CASE("hostile corpus: a stop request cancels the run", "[lmp][hostile]") {
  FakeScene scene;
  std::stop_source source;
  RunOptions options;
  options.control.stop = source.get_token();
  // The host stops the run from inside a callback, as a supervisor thread would.
  (void)scene.globals.set_function("tick", [&](const CallArgs&) -> Result<Value> {
    source.request_stop();
    return Value();
  });
  auto p = compile("for i in range(1000):\n    tick()\n");
  REQUIRE(p);
  auto r = run(**p, scene.globals, options);
  REQUIRE_FALSE(r);
  CHECK(r.error().code == ErrorCode::cancelled);
}

TEST_CASE("hostile corpus: a throwing host function becomes a user error", "[lmp][hostile]") {
  FakeScene scene;
  (void)scene.globals.set_function("boom", [](const CallArgs&) -> Result<Value> { throw std::runtime_error("kaput"); });
  auto p = compile("x = 1\nboom()\n");
  REQUIRE(p);
  auto r = run(**p, scene.globals);
  REQUIRE_FALSE(r);
  CHECK(r.error().code == ErrorCode::user);
  CHECK(r.error().message.find("kaput") != std::string::npos);
}

TEST_CASE("hostile corpus: deeply nested values built in a loop die without recursion", "[lmp][hostile]") {
  FakeScene scene;
  RunOptions options;
  options.budgets.max_loop_iterations = 400'000;
  options.budgets.max_steps = 50'000'000;
  auto p = compile("a = []\nfor i in range(300000):\n    a = [a]\nret_val = len(a)\ns = f'{a}'\n");
  REQUIRE(p);
  auto r = run(**p, scene.globals, options);
  REQUIRE(r);  // printing caps the depth instead of recursing a million levels
  CHECK(r->result.as_int() == 1);
  const Value* s = r->variable("s");
  REQUIRE(s != nullptr);
  CHECK(s->as_string().find("[...]") != std::string::npos);
}

TEST_CASE("hostile corpus: globals refuse underscore and keyword names", "[lmp][hostile]") {
  Globals g;
  CHECK(g.set("__import__", Value(1)).error().code == ErrorCode::invalid_argument);
  CHECK(g.set("_x", Value(1)).error().code == ErrorCode::invalid_argument);
  CHECK(g.set("import", Value(1)).error().code == ErrorCode::invalid_argument);
  CHECK(g.set("ok_name", Value(1)).ok());
}

TEST_CASE("hostile corpus: repeating an empty sequence a billion times is instant (found by the fuzzer)", "[lmp][hostile]") {
  Globals g;
  auto p = compile("x = [] * 140**4\ny = '' * 10**18\nz = () * 10**18\nret_val = (x, y, z)\n");
  REQUIRE(p);
  RunOptions o;
  o.control.deadline = Clock::now() + std::chrono::seconds(5);
  auto r = run(**p, g, o);
  REQUIRE(r);
  CHECK(r->result.repr() == "([], '', ())");
}

TEST_CASE("hostile corpus: ranges near the int64 limits do not overflow", "[lmp][hostile]") {
  Globals g;
  auto p = compile(
      "big = 9223372036854775807\nsmall = -big - 1\nr = range(small, big, 2**62)\n"
      "ret_val = (len(r), list(range(big - 5, big, 10)), big - 1 in range(small, big), len(range(big, small, small)))\n");
  REQUIRE(p);
  auto r = run(**p, g);
  REQUIRE(r);
  CHECK(r->result.repr() == "(4, [9223372036854775802], True, 2)");
}
