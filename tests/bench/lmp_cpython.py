#!/usr/bin/python3
"""The LMP benchmark's programs under CPython: `exec` of the compiled code.

The same two programs as tests/bench/bench_lmp.cpp (the 10-line affordance
LMP and the 10 lines with two loops, read from that file), with host objects that do what the
C++ benchmark's do: a map whose item assignment checks a 3-index key and
counts, an object whose `aabb` is a pair of 3-tuples and `position` a
3-tuple (a tuple, not a numpy array, which would make CPython slower), and
`cm2index` returning an int. A fresh globals dict per run, as the library
starts each run from its globals. Prints microseconds per run (best of 7).

  /usr/bin/python3 tests/bench/lmp_cpython.py
"""
import os
import re
import sys
import timeit

def programs():
    """The two programs, read from bench_lmp.cpp's raw string literals: one text for both sides."""
    src = open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "bench_lmp.cpp")).read()
    found = dict(re.findall(r'const char\* (k\w+) = R"\((.*?)\)";', src, re.S))
    return found["kTenLine"], found["kLoop"]


TEN_LINE, LOOP = programs()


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
