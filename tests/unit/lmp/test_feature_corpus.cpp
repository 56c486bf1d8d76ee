// The feature corpus: VoxPoser-style programs written for this project, each
// with its expected ret_val (as Python would print it) or expected effect on
// the fake scene's maps and calls.

#include <catch2/catch.hpp>

#include "fake_host.hpp"

using namespace lmp_test;

namespace {

RunResult run_ok(FakeScene& scene, const std::string& src) {
  auto program = compile(src);
  if (!program) FAIL("compile failed: " << program.error().message << "\n--- source:\n" << src);
  auto result = run(**program, scene.globals);
  if (!result) FAIL("run failed: " << result.error().describe() << "\n--- source:\n" << src);
  return std::move(result).value();
}

struct ValueCase {
  const char* name;
  const char* source;
  const char* expected_repr;  // repr(ret_val), as CPython prints it
};

// Programs whose result is a plain value.
const ValueCase kValueCases[] = {
    {"arithmetic and precedence", "ret_val = 1 + 2 * 3 - 4 / 2 + 2 ** 3 ** 2 // 100 - -3", "13.0"},
    {"python division and modulo", "ret_val = (7 // 2, -7 // 2, 7 % 3, -7 % 3, 7.5 // 2, -7.5 % 2)", "(3, -4, 1, 2, 3.0, 0.5)"},
    {"int float mixing", "a = 3\nb = 0.5\nret_val = [a * b, a + True, a / 3, 2 ** -1, 10 ** 3]", "[1.5, 4, 1.0, 0.5, 1000]"},
    {"comparison chains", "x = 5\nret_val = [1 < x < 10, 1 < x > 6, x == 5.0, x != 5, 'a' < 'b' <= 'b']",
     "[True, False, True, False, True]"},
    {"boolean ops return operands", "ret_val = (0 or 'x', 3 and 4, None or [], not 0, 1 if [] else 2)",
     "('x', 4, [], True, 2)"},
    {"nested tuple unpacking",
     "(min_x, min_y, min_z), (max_x, max_y, max_z) = (1, 2, 3), (4, 5, 6)\nret_val = max_x - min_x + max_z * min_y",
     "15"},
    {"swap and chained assignment", "a = b = 1\nb = 2\na, b = b, a\nret_val = [a, b]", "[2, 1]"},
    {"augmented assignment", "x = 10\nx += 5\nx -= 3\nx *= 2\nx //= 5\nx **= 2\nx %= 7\ny = 1.0\ny /= 4\nret_val = (x, y)",
     "(2, 0.25)"},
    {"list += extends in place", "a = [1]\nb = a\na += [2, 3]\nret_val = b", "[1, 2, 3]"},
    {"if elif else", "v = []\nfor x in [-2, 0, 3, 12]:\n    if x < 0:\n        v.append('neg')\n    elif x == 0:\n        v.append('zero')\n"
     "    elif x < 10:\n        v.append('small')\n    else:\n        v.append('big')\nret_val = v",
     "['neg', 'zero', 'small', 'big']"},
    {"for with break and continue",
     "total = 0\nfor i in range(100):\n    if i % 2 == 1:\n        continue\n    if i > 10:\n        break\n    total += i\nret_val = total",
     "30"},
    {"range forms", "ret_val = [list(range(3)), list(range(2, 5)), list(range(10, 0, -3)), len(range(0, 10, 4))]",
     "[[0, 1, 2], [2, 3, 4], [10, 7, 4, 1], 3]"},
    {"zip and enumerate", "out = []\nfor i, (a, b) in enumerate(zip([1, 2, 3], 'xyz'), start=1):\n    out.append(f'{i}{b}{a}')\nret_val = out",
     "['1x1', '2y2', '3z3']"},
    {"builtins min max abs round", "ret_val = [min(3, 1, 2), max([4, 9, 2]), abs(-2.5), round(2.5), round(3.5), round(2.675, 2), int(-3.9), float('1.5')]",
     "[1, 9, 2.5, 2, 4, 2.67, -3, 1.5]"},
    {"f-strings and format specs",
     "x = 3.14159\nn = 42\nname = 'cup'\nret_val = f'{name}: {x:.2f} {n:5d}|{n:<4}|{name!r} {x * 2:.1f} {{ok}} {0.25:.0%} {1234567:,}'",
     "\"cup: 3.14    42|42  |'cup' 6.3 {ok} 25% 1,234,567\""},
    {"strings and methods", "s = '  Blue Block  '\nwords = s.strip().lower().split(' ')\nret_val = ['-'.join(words), 'block' in s.lower(), s.strip()[0:4], len(words)]",
     "['blue-block', True, 'Blue', 2]"},
    {"list methods and slicing", "a = [5, 3, 8, 1]\na.append(7)\na.insert(0, 9)\nb = a[1:4]\nc = a[::-1]\na.sort()\nret_val = (a, b, c, a.pop(), a.index(5))",
     "([1, 3, 5, 7, 8], [5, 3, 8], [7, 1, 8, 3, 5, 9], 9, 2)"},
    {"dicts", "d = {'a': 1, 'b': 2}\nd['c'] = 3\nd['a'] += 10\nret_val = (d, d.get('z', 0), sorted(d.keys()), list(d.items())[0], 'b' in d)",
     "({'a': 11, 'b': 2, 'c': 3}, 0, ['a', 'b', 'c'], ('a', 11), True)"},
    {"np vector helpers",
     "a = np.array([1, 2, 3])\nb = np.array([4, 5, 6])\nret_val = [np.dot(a, b), np.cross(a, b).tolist(), np.linalg.norm(np.array([3, 4])), np.mean(a), np.min(b), np.max(b), np.argmin([3, 1, 2]), np.argmax([3, 1, 2])]",
     "[32.0, [-3.0, 6.0, -3.0], 5.0, 2.0, 4.0, 6.0, 1, 0]"},
    {"np arithmetic with scalars and vectors",
     "p = np.array([1.0, 2.0, 3.0])\nq = (p + 1) * 2 - p / 2\nret_val = (q.tolist(), (-p).tolist(), np.clip([-1, 0.5, 9], 0, 1).tolist(), np.zeros(2).tolist(), np.ones(3).sum())",
     "([3.5, 5.0, 6.5], [-1.0, -2.0, -3.0], [0.0, 0.5, 1.0], [0.0, 0.0], 3.0)"},
    {"np trigonometry", "ret_val = (np.cos(0), np.sin(np.pi / 2), round(np.cos(np.pi), 6), np.sin(np.array([0, 0])).tolist())",
     "(1.0, 1.0, -1.0, [0.0, 0.0])"},
    {"np arctan2", "ret_val = (round(np.arctan2(1, 1), 6), np.arctan2(0, -1) == np.pi, np.arctan2(-1, 0) < 0)",
     "(0.785398, True, True)"},
    {"np array indexing and assignment", "p = np.array([1, 2, 3])\np[2] += 5\np[0] = p[1] * 2\nx, y, z = p\nret_val = (x, y, z, len(p), p.shape)",
     "(4.0, 2.0, 8.0, 3, (3,))"},
    {"conditional expression and membership",
     "objs = ['mug', 'plate']\nout = []\nfor o in ['mug', 'cup']:\n    out.append('found' if o in objs else 'missing')\nret_val = (out, 'cup' not in objs)",
     "(['found', 'missing'], True)"},
    {"print goes to the log", "print('moving', 3, 2.5)\nprint('a', 'b', sep='-')\nret_val = None", "None"},
    {"line continuation in brackets and backslash",
     "total = (1 +\n         2 +\n         3)\nitems = [\n    'a',  # first\n    'b',\n]\nx = 1 + \\\n    2\nret_val = (total, items, x)",
     "(6, ['a', 'b'], 3)"},
    {"comments and blank lines", "# Query: do nothing.\n\nx = 1  # one\n\n\n# trailing comment\nret_val = x", "1"},
    {"sum any all sorted", "v = [3, 1, 2]\nret_val = (sum(v), sum([0.5, 0.25]), any([0, 0, 1]), all([1, 0]), sorted(v, reverse=True), tuple(reversed(v)))",
     "(6, 0.75, True, False, [3, 2, 1], (2, 1, 3))"},
    {"float printing like python", "ret_val = [0.1 + 0.2, 1e16, 1e-5, 100000.0, 2.0 / 3, 1.5e300 * 1e10 > 1]",
     "[0.30000000000000004, 1e+16, 1e-05, 100000.0, 0.6666666666666666, True]"},
    {"one-line blocks and pass", "x = 0\nif x == 0: x = 5\nfor i in range(2): pass\nret_val = x", "5"},
    {"nested loops", "pairs = []\nfor i in range(3):\n    for j in range(3):\n        if j >= i:\n            break\n        pairs.append((i, j))\nret_val = pairs",
     "[(1, 0), (2, 0), (2, 1)]"},
    {"tuple and string repetition", "ret_val = ((0,) * 3, 'ab' * 2, [None] * 2, 3 * [1])", "((0, 0, 0), 'abab', [None, None], [1, 1, 1])"},
    {"is None checks", "x = None\ny = [1]\nret_val = (x is None, y is not None, y is y)", "(True, True, True)"},
    {"hex and underscores in numbers", "ret_val = (0x10, 1_000, 0b101, 1.5e3)", "(16, 1000, 5, 1500.0)"},
    {"triple quoted and raw strings", "s = '''two\nlines'''\nr = r'a\\nb'\nret_val = (s.split('\\n'), len(r))", "(['two', 'lines'], 4)"},
};

}  // namespace

TEST_CASE("feature corpus: value programs", "[lmp][corpus]") {
  for (const auto& c : kValueCases) {
    SECTION(c.name) {
      FakeScene scene;
      const auto r = run_ok(scene, c.source);
      CHECK(r.result.repr() == c.expected_repr);
    }
  }
}

TEST_CASE("feature corpus: print output is captured per run", "[lmp][corpus]") {
  FakeScene scene;
  const auto r = run_ok(scene, "print('moving', 3, 2.5)\nprint('a', 'b', sep='-')\nprint(f'{[1, 2]}')");
  REQUIRE(r.printed.size() == 3);
  CHECK(r.printed[0] == "moving 3 2.5");
  CHECK(r.printed[1] == "a-b");
  CHECK(r.printed[2] == "[1, 2]");
  CHECK_FALSE(r.result_assigned);
}

TEST_CASE("feature corpus: affordance map above an object", "[lmp][corpus]") {
  FakeScene scene;
  const auto r = run_ok(scene, R"(# Query: a point 10cm above the blue block.
affordance_map = get_empty_affordance_map()
block = parse_query_obj('blue block')
(min_x, min_y, min_z), (max_x, max_y, max_z) = block.aabb
center_x, center_y, center_z = block.position
# 10cm above the top
z = max_z + cm2index(10, 'z')
affordance_map[center_x, center_y, z] = 1
ret_val = affordance_map
)");
  REQUIRE(scene.maps.size() == 1);
  const auto& m = *scene.maps[0];
  CHECK(m.sum() == 1.0);
  CHECK(m.at(2, 2, 3) == 1.0);  // center (2, 2), max_z 2 + 1 voxel
  CHECK(r.result.host() == scene.maps[0].get());
}

TEST_CASE("feature corpus: whole-map and block slice assignment", "[lmp][corpus]") {
  FakeScene scene;
  run_ok(scene, R"(velocity_map = get_empty_velocity_map()
velocity_map[:, :, :] = 0.5
velocity_map[0:2, :, 7] = 1
velocity_map[-1, -1, -1] = 0
ret_val = velocity_map
)");
  const auto& m = *scene.maps[0];
  CHECK(m.at(3, 3, 3) == 0.5);
  CHECK(m.at(0, 5, 7) == 1.0);
  CHECK(m.at(1, 0, 7) == 1.0);
  CHECK(m.at(2, 0, 7) == 0.5);
  CHECK(m.at(7, 7, 7) == 0.5);
  CHECK(m.at(0, 0, 0) == 0.0);  // map indices clamp (as VoxPoser's maps do), so -1 is 0
  CHECK(m.sum() == Approx(0.5 * (512 - 16 - 1) + 16 * 1.0));
}

TEST_CASE("feature corpus: avoidance around objects in a loop", "[lmp][corpus]") {
  FakeScene scene;
  run_ok(scene, R"(avoidance_map = get_empty_avoidance_map()
for name in objects:
    obj = parse_query_obj(name)
    (x0, y0, z0), (x1, y1, z1) = obj.aabb
    avoidance_map[x0:x1 + 1, y0:y1 + 1, z0:z1 + 1] = 1
ret_val = avoidance_map
)");
  const auto& m = *scene.maps[0];
  CHECK(m.sum() == 27 + 8);  // 3x3x3 blue block + 2x2x2 red block
  CHECK(m.at(1, 1, 0) == 1.0);
  CHECK(m.at(6, 6, 1) == 1.0);
  CHECK(m.at(4, 4, 4) == 0.0);
}

TEST_CASE("feature corpus: composer calls execute with keyword maps", "[lmp][corpus]") {
  FakeScene scene;
  run_ok(scene, R"(movable = parse_query_obj('gripper')
affordance_map = get_empty_affordance_map()
affordance_map[5, 5, 3] = 1
velocity_map = get_empty_velocity_map()
execute(movable, affordance_map=affordance_map, velocity_map=velocity_map)
reset_to_default_pose()
)");
  REQUIRE(scene.calls.size() == 5);
  CHECK(scene.calls[0] == "parse_query_obj:gripper");
  CHECK(scene.calls[3] == "execute");
  CHECK(scene.calls[4] == "reset_to_default_pose");
  REQUIRE(scene.execute_kwargs.count("affordance_map") == 1);
  CHECK(scene.execute_kwargs["affordance_map"].host() == scene.maps[0].get());
  CHECK(scene.execute_kwargs["velocity_map"].host() == scene.maps[1].get());
  CHECK(scene.maps[0]->at(5, 5, 3) == 1.0);
}

TEST_CASE("feature corpus: float indices round half to even and clamp", "[lmp][corpus]") {
  FakeScene scene;
  run_ok(scene, R"(m = get_empty_affordance_map()
p = parse_query_obj('red block').position
m[p[0], p[1], p[2] + 100] = 1
m[2.5, 3.5, -20] = 2
ret_val = m
)");
  const auto& m = *scene.maps[0];
  CHECK(m.at(6, 6, 7) == 1.0);  // (5.5, 5.5) rounds to 6; z clamps to 7
  CHECK(m.at(2, 4, 0) == 2.0);  // 2.5 -> 2, 3.5 -> 4, -20 clamps to 0
}

TEST_CASE("feature corpus: conditional edits depending on object geometry", "[lmp][corpus]") {
  FakeScene scene;
  const auto r = run_ok(scene, R"(blue = parse_query_obj('blue block')
red = parse_query_obj('red block')
dist = np.linalg.norm(blue.position - red.position)
if dist > 3:
    verdict = f'far ({dist:.1f} voxels)'
else:
    verdict = 'near'
ret_val = verdict
)");
  CHECK(r.result.as_string() == "far (5.0 voxels)");  // |(3.5, 3.5, 0.5)| = 4.97
}

TEST_CASE("feature corpus: variables and stats are reported", "[lmp][corpus]") {
  FakeScene scene;
  const auto r = run_ok(scene, "a = 1\nfor i in range(4):\n    a *= 2\nret_val = a");
  CHECK(r.result.as_int() == 16);
  REQUIRE(r.variable("i") != nullptr);
  CHECK(r.variable("i")->as_int() == 3);
  CHECK(r.variable("range") == nullptr);
  CHECK(r.stats.loop_iterations == 4);
  CHECK(r.stats.steps > 10);
}

TEST_CASE("feature corpus: host errors keep their code and gain a location", "[lmp][corpus]") {
  FakeScene scene;
  auto p = compile("x = 1\nobj = parse_query_obj('green mug')\n");
  REQUIRE(p);
  auto r = run(**p, scene.globals);
  REQUIRE_FALSE(r);
  CHECK(r.error().code == ErrorCode::not_found);
  CHECK(r.error().message.find("line 2") != std::string::npos);
  CHECK(r.error().message.find("green mug") != std::string::npos);
}
