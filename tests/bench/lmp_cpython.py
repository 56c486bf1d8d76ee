#!/usr/bin/python3
"""The LMP benchmark's programs under CPython: `exec` of the compiled code.

The same two programs as tests/bench/bench_lmp.cpp (the 10-line affordance
LMP and the 10 lines with two loops), with host objects that do what the
C++ benchmark's do: a map whose item assignment checks a 3-index key and
counts, an object whose `aabb` is a pair of 3-tuples and `position` a
3-tuple (a tuple, not a numpy array, which would make CPython slower), and
`cm2index` returning an int. A fresh globals dict per run, as the library
starts each run from its globals. Prints microseconds per run (best of 7).

  /usr/bin/python3 tests/bench/lmp_cpython.py
"""
import sys
import timeit

TEN_LINE = """# Query: a point 5cm above the blue cup.
affordance_map = get_empty_affordance_map()
cup = parse_query_obj('blue cup')
(min_x, min_y, min_z), (max_x, max_y, max_z) = cup.aabb
center_x, center_y, center_z = cup.position
z = max_z + cm2index(5, 'z')
affordance_map[center_x, center_y, z] = 1
label = f'target at ({center_x:.0f}, {center_y:.0f}, {z})'
ret_val = affordance_map
"""

LOOP = """points = []
for i in range(20):
    x = i * 2 + 1
    if x % 3 == 0:
        continue
    points.append((x, x + 1, 5))
total = 0
for (a, b, c) in points:
    total += a * b - c
ret_val = total
"""


class NullMap:
    def __init__(self):
        self.writes = 0

    def __setitem__(self, key, value):
        if not (isinstance(key, tuple) and len(key) == 3):
            raise IndexError("a voxel map takes three indices")
        self.writes += 1


class Obj:
    @property
    def aabb(self):
        return ((10, 20, 0), (30, 40, 12))

    @property
    def position(self):
        return (20.0, 30.0, 6.0)


def make_globals():
    m, o = NullMap(), Obj()
    return {
        "get_empty_affordance_map": lambda: m,
        "parse_query_obj": lambda name: o,
        "cm2index": lambda a, axis: int(a),
    }


def per_run_us(source, number=20000):
    code = compile(source, "<lmp>", "exec")
    base = make_globals()

    def once():
        exec(code, dict(base))

    once()
    return min(timeit.repeat(once, number=number, repeat=7)) / number * 1e6


def main():
    print("# CPython %s" % sys.version.split()[0])
    print("cpython/ten_line_us %.3f" % per_run_us(TEN_LINE))
    print("cpython/loop_us %.3f" % per_run_us(LOOP, number=5000))


if __name__ == "__main__":
    main()
