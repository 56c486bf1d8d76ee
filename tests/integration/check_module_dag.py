#!/usr/bin/python3
"""The module rules of docs/architecture.md, checked on the sources.

* The "may use" column of the module table: a module's public headers
  (include/vireskill/<m>/) and sources (src/<m>/) include only its own
  headers and those of the modules it may use ("everything below" = every
  row below it in the table). A row may name single headers as exceptions
  ("only `sim/executor_config.hpp` may use lmp").
* No private dependency's header appears under include/vireskill/.
* The umbrella header vireskill/vireskill.hpp reaches every public header of
  the library (not the sim and testing components, nor two helpers).

    check_module_dag.py SOURCE_DIR      exit 0 when every rule holds
"""
import os
import re
import sys

PRIVATE = ["ompl/", "fcl/", "ccd/", "sqlite3.h", "curl/", "mujoco/", "nlohmann/", "CLI/", "httplib.h",
           "GL/", "EGL/", "stb_", "pybind11/", "boost/"]
INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]', re.M)


def module_table(architecture):
    rows = []
    in_table = False
    for line in open(architecture, encoding="utf-8"):
        if line.startswith("| module | public headers"):
            in_table = True
            continue
        if in_table:
            if not line.startswith("|"):
                break
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if set(cells[0]) <= set("-"):
                continue
            rows.append((cells[0].strip("`"), cells[-1]))
    names = [n for n, _ in rows]
    rules = {}
    for i, (name, uses) in enumerate(rows):
        allowed = set()
        exceptions = {}  # header (relative to include/vireskill) -> extra modules
        if "everything below" in uses:
            allowed |= {n for n in names[i + 1:] if n != "testing"}
        for m in re.findall(r"`?\b(" + "|".join(map(re.escape, names)) + r")\b`?", uses.split(";")[0]):
            allowed.add(m)
        for header, extra in re.findall(r"only `([\w/]+\.hpp)` may use (\w+)", uses):
            exceptions[header] = {extra}
        rules[name] = (allowed, exceptions)
    return rules


# The umbrella header's own components and helpers it need not name.
UMBRELLA_SKIPS = ("sim/", "ros/", "testing/", "vireskill.hpp", "core/encoding.hpp", "core/noncopyable.hpp")


def umbrella_gaps(root):
    """Public headers of the library that vireskill/vireskill.hpp does not
    reach (directly or through a module's own umbrella, one level down)."""
    inc_root = os.path.join(root, "include", "vireskill")

    def includes(rel):
        text = open(os.path.join(inc_root, rel), encoding="utf-8").read()
        return {i[len("vireskill/"):] for i in INCLUDE.findall(text) if i.startswith("vireskill/")}

    reached = includes("vireskill.hpp")
    for rel in list(reached):
        if os.path.exists(os.path.join(inc_root, rel)):
            reached |= includes(rel)
    gaps = []
    for dirpath, _, files in os.walk(inc_root):
        for f in files:
            rel = os.path.relpath(os.path.join(dirpath, f), inc_root).replace(os.sep, "/")
            if f.endswith(".hpp") and not rel.startswith(UMBRELLA_SKIPS) and rel != "export.hpp" and rel not in reached:
                gaps.append(f"include/vireskill/vireskill.hpp: does not include vireskill/{rel} (the whole public API)")
    return sorted(gaps)


def main():
    root = sys.argv[1]
    rules = module_table(os.path.join(root, "docs", "architecture.md"))
    problems = []
    checked = 0
    for module, (allowed, exceptions) in rules.items():
        for base, private_ok in ((os.path.join(root, "include", "vireskill", module), False),
                                 (os.path.join(root, "src", module), True)):
            if not os.path.isdir(base):
                continue
            for dirpath, _, files in os.walk(base):
                for f in files:
                    if not f.endswith((".hpp", ".cpp", ".h")):
                        continue
                    path = os.path.join(dirpath, f)
                    rel = os.path.relpath(path, root)
                    header_key = os.path.relpath(path, os.path.join(root, "include", "vireskill")) \
                        if not private_ok else None
                    source_key = f"{module}/{os.path.splitext(f)[0]}.hpp"
                    extra = exceptions.get(header_key, set()) | exceptions.get(source_key, set())
                    text = open(path, encoding="utf-8", errors="replace").read()
                    checked += 1
                    for inc in INCLUDE.findall(text):
                        if not private_ok and any(inc.startswith(p) for p in PRIVATE):
                            problems.append(f"{rel}: public header includes the private dependency <{inc}>")
                        target = None
                        if inc.startswith("vireskill/"):
                            parts = inc.split("/")
                            target = parts[1] if len(parts) > 2 else None
                        elif "/" in inc and inc.split("/")[0] in rules and private_ok:
                            target = inc.split("/")[0]  # a private header of another module
                        if target is None or target == module:
                            continue
                        if target not in allowed and target not in extra:
                            problems.append(f"{rel}: {module} includes {inc} ({target} is not in its 'may use')")
    problems += umbrella_gaps(root)
    for p in problems:
        print(p)
    print(f"module rules: {checked} files checked, {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
