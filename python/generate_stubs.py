#!/usr/bin/python3
"""Writes the typing stubs of vireskill._core (checked in under python/vireskill/_core/).

    PYTHONPATH=<build>/python python/generate_stubs.py OUT_DIR     write OUT_DIR/vireskill/_core/*.pyi
    PYTHONPATH=<build>/python python/generate_stubs.py --check DIR  exit 1 when DIR's stubs are stale

mypy's stubgen reads the extension; pybind11's shape annotations
(numpy.ndarray[numpy.float64[3,1]]) are not valid typing, so arrays become
numpy.typing.NDArray of their dtype (numpy.typing.ArrayLike for parameters),
and the members pybind11 can only type as object / Any / list get the types
the docs give them (PRECISE).
"""
import filecmp
import os
import re
import sys
import tempfile

# This script sits beside the source package (python/vireskill, without the
# extension): keep it off the path so the built package is the one imported.
sys.path = [p for p in sys.path if os.path.abspath(p or ".") != os.path.dirname(os.path.abspath(__file__))]

import mypy.stubgenc  # noqa: E402
from mypy.stubgen import main as stubgen  # noqa: E402

# stubgen reads types out of docstrings: it takes "The accounting label: ..."
# for a type, and a name(...) quoted in a method's prose for an overload. The
# types are in pybind11's signature lines only — the first line of a
# function's docstring ("name(self: X, ...) -> T", or "1. name(...)" lines for
# overloads) and the getter's "(self: X) -> T" — so stubgen is shown those
# lines and never the prose a docstring carries (any docstring may be prose).
_SIGNATURE = re.compile(r"^(\d+\. )?(\w+)?\(")


# stubgen's signature parser gives up on a bare `*` (keyword-only parameters
# follow): it is taken out of the line stubgen reads, and put back into the
# stub before the first keyword-only parameter (_KW_ONLY: (function, parameter)).
_KW_ONLY = set()
_STAR = re.compile(r", \*, (\w+):")


def _signature_lines(docstr, name=None):
    if docstr is None:
        return None
    kept = [line for line in docstr.splitlines()
            if (m := _SIGNATURE.match(line)) and (m.group(2) in (None, name) or name is None) and "->" in line]
    for i, line in enumerate(kept):
        star = _STAR.search(line)
        if star:
            _KW_ONLY.add((_SIGNATURE.match(line).group(2) or name, star.group(1)))
            kept[i] = _STAR.sub(r", \1:", line)
    return "\n".join(kept) or None


def restore_keyword_only(text: str) -> str:
    lines = []
    for line in text.splitlines():
        m = re.match(r"\s*def (\w+)\(", line)
        if m:
            for fname, param in _KW_ONLY:
                if fname == m.group(1) and f", {param}:" in line and ", *, " not in line:
                    line = line.replace(f", {param}:", f", *, {param}:", 1)
        lines.append(line)
    return "\n".join(lines) + "\n"


def _on_signatures(original, with_name):
    def wrapped(docstr, *args):
        lines = _signature_lines(docstr, args[0] if with_name and args else None)
        return original(lines, *args) if lines is not None else None
    return wrapped


mypy.stubgenc.infer_sig_from_docstring = _on_signatures(mypy.stubgenc.infer_sig_from_docstring, True)
mypy.stubgenc.infer_ret_type_sig_from_docstring = _on_signatures(mypy.stubgenc.infer_ret_type_sig_from_docstring, True)
mypy.stubgenc.infer_ret_type_sig_from_anon_docstring = _on_signatures(
    mypy.stubgenc.infer_ret_type_sig_from_anon_docstring, False)
mypy.stubgenc.infer_prop_type_from_docstring = lambda docstr: None  # pybind11 never writes "name: type" lines

# stubgen skips modules named like tests (".testing"), but ours is the fakes'
# public API: it is generated under another name and renamed.
import vireskill._core  # noqa: E402

sys.modules["vireskill._core.fakes_for_stubs"] = vireskill._core.testing

MODULES = ["vireskill._core", "vireskill._core.sim", "vireskill._core.fakes_for_stubs"]
ARRAY = re.compile(r"numpy\.ndarray\[numpy\.(float64|float32|uint8|int32)(\[[^\]]*\])?(, flags\.[a-z_]+)*\]")


def static_methods(module_name: str) -> dict:
    """{(class, method): "def name(args) -> result: ..."} for static methods,
    which stubgen 1.0 writes as instance methods taking *args."""
    import importlib
    import inspect

    module = sys.modules.get(module_name) or importlib.import_module(module_name)
    found = {}
    for cname, cls in vars(module).items():
        if not inspect.isclass(cls):
            continue
        for mname in dir(cls):
            if isinstance(inspect.getattr_static(cls, mname, None), staticmethod):
                doc = (getattr(cls, mname).__doc__ or "").strip().splitlines()
                sig = doc[0] if doc and doc[0].startswith(mname + "(") else mname + "(*args, **kwargs) -> Any"
                if module_name == "vireskill._core":
                    sig = sig.replace("vireskill._core.", "")
                found[(cname, mname)] = f"@staticmethod\n    def {sig}: ..."
    return found


def with_classes(text: str):
    """(the class a line of a stub belongs to, or the last class seen, the line)."""
    cls = None
    for line in text.splitlines():
        m = re.match(r"class (\w+)", line)
        if m:
            cls = m.group(1)
        yield cls, line


def fix_static_methods(text: str, statics: dict) -> str:
    lines = []
    for cls, line in with_classes(text):
        m = re.match(r"    def (\w+)\(self, \*args, \*\*kwargs\) -> Any: \.\.\.$", line)
        if m and (cls, m.group(1)) in statics:
            line = "    " + statics[(cls, m.group(1))]
        lines.append(line)
    return "\n".join(lines) + "\n"


def without_constructor(module_name: str) -> set:
    """Classes the library makes and Python cannot (no __init__ bound): stubgen
    gives them an `__init__(self, *args, **kwargs)` that would accept anything."""
    import importlib
    import inspect

    module = sys.modules.get(module_name) or importlib.import_module(module_name)
    # pybind11 leaves such a class the type's own slot (it raises "No constructor defined!").
    return {name for name, cls in vars(module).items()
            if inspect.isclass(cls) and type(vars(cls).get("__init__")).__name__ == "wrapper_descriptor"}


def drop_false_constructors(text: str, classes: set) -> str:
    lines = []
    for cls, line in with_classes(text):
        if cls in classes and line == "    def __init__(self, *args, **kwargs) -> None: ...":
            continue
        lines.append(line)
    # A class left with no member keeps a body.
    out = []
    for i, line in enumerate(lines):
        out.append(line)
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if re.match(r"class \w+.*:$", line) and not nxt.startswith("    "):
            out.append("    ...")
    return "\n".join(out) + "\n"


# What pybind11 can only call "object", "Any" or "list", typed as the docs say:
# (module stub, class or None for a module function, the generated line, the line written).
PRECISE = [
    ("__init__", "Environment", "def detect(self, name: str) -> ObjectObservation: ...",
     "def detect(self, name: str) -> Optional[ObjectObservation]: ..."),
    ("__init__", "Environment", "def sensors(self, *args, **kwargs) -> Any: ...",
     "def sensors(self) -> Optional[Sensors]: ..."),
    ("__init__", "Environment", "def arm_reading(self, *args, **kwargs) -> Any: ...",
     "def arm_reading(self) -> Optional[ArmReading]: ..."),
    ("__init__", "ExecutorConfig", "arm: RobotModel", "arm: Optional[RobotModel]"),
    ("__init__", "Frame", "def depth_mm(self) -> object: ...",
     "def depth_mm(self) -> Optional[numpy.typing.NDArray[numpy.uint16]]: ..."),
    ("__init__", "Frame", "def segments(self) -> object: ...",
     "def segments(self) -> Optional[numpy.typing.NDArray[numpy.uint8]]: ..."),
    ("__init__", "ExportReport", "def problems(self) -> list: ...",
     "def problems(self) -> List[Tuple[str, int, str]]: ..."),
    ("__init__", "ImportReport", "def problems(self) -> list: ...", "def problems(self) -> List[Tuple[int, str]]: ..."),
    ("__init__", "PlanContext", "def examples(self) -> list: ...",
     "def examples(self) -> List[Tuple[Skill, float, str]]: ..."),
    ("__init__", None, "def error_code_names() -> list: ...", "def error_code_names() -> List[str]: ..."),
]
# A parameter that is an Eigen vector or matrix takes any array-like (a list
# of three numbers for a point: Aabb([0, 0, 0], [1, 1, 1])); a value returned
# or stored is an ndarray.
PARAMETER_ARRAY = re.compile(r"(\w+: )numpy\.typing\.NDArray\[numpy\.float64\]")


def precise(text: str, stub: str) -> str:
    cls = None
    lines = []
    used = set()
    for line in text.splitlines():
        m = re.match(r"class (\w+)", line)
        if m:
            cls = m.group(1)
        elif line and not line.startswith(" "):
            cls = None
        for i, (where, owner, generated, written) in enumerate(PRECISE):
            if where == stub and owner == cls and line.strip() == generated:
                line = line.replace(generated, written)
                used.add(i)
        if line.lstrip().startswith("def ") and "(" in line:
            head, _, result = line.partition(") ->")
            line = PARAMETER_ARRAY.sub(r"\1numpy.typing.ArrayLike", head) + (") ->" + result if result else "")
        lines.append(line)
    # An entry that matched nothing means the bindings changed: say so rather than type stale.
    stale = [PRECISE[i] for i in range(len(PRECISE)) if PRECISE[i][0] == stub and i not in used]
    if stale:
        raise SystemExit("generate_stubs.py: PRECISE entries that no longer match: " + repr(stale))
    return "\n".join(lines) + "\n"


def generate(out: str) -> list:
    """Writes out/vireskill/_core/{__init__,sim,testing}.pyi; returns their paths relative to `out`."""
    with tempfile.TemporaryDirectory() as tmp:
        args = []
        for m in MODULES:
            args += ["-m", m]
        stubgen(args + ["-o", tmp])
        core = os.path.join(tmp, "vireskill", "_core")
        os.replace(os.path.join(core, "fakes_for_stubs.pyi"), os.path.join(core, "testing.pyi"))
        target = os.path.join(out, "vireskill", "_core")
        os.makedirs(target, exist_ok=True)
        files = []
        for n in sorted(os.listdir(core)):
            if not n.endswith(".pyi"):
                continue
            text = open(os.path.join(core, n)).read()
            module = "vireskill._core" + ("" if n == "__init__.pyi" else "." + n[:-4].replace("testing", "fakes_for_stubs"))
            text = fix_static_methods(text, static_methods(module))
            text = drop_false_constructors(text, without_constructor(module))
            text = restore_keyword_only(text)
            text = ARRAY.sub(lambda m: f"numpy.typing.NDArray[numpy.{m.group(1)}]", text)
            text = precise(text, n[:-4])
            if "numpy.typing" in text and "import numpy.typing" not in text:
                text = text.replace("import numpy\n", "import numpy\nimport numpy.typing\n", 1)
            text = "# Generated by python/generate_stubs.py from vireskill._core: do not edit.\n" + text
            with open(os.path.join(target, n), "w") as f:
                f.write(text)
            files.append(os.path.join("vireskill", "_core", n))
    return files


def main() -> int:
    if len(sys.argv) >= 3 and sys.argv[1] == "--check":
        with tempfile.TemporaryDirectory() as tmp:
            fresh = generate(tmp)  # the files as they would be written
            stale = [f for f in fresh if not os.path.exists(os.path.join(sys.argv[2], f))
                     or not filecmp.cmp(os.path.join(tmp, f), os.path.join(sys.argv[2], f), shallow=False)]
            if stale:
                print("stale typing stubs (regenerate with python/generate_stubs.py python):", *stale, sep="\n  ")
                return 1
            print(f"{len(fresh)} stub files are current")
            return 0
    generate(sys.argv[1] if len(sys.argv) > 1 else ".")
    return 0


if __name__ == "__main__":
    sys.exit(main())
