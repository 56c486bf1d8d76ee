"""Builds vireskill's C++ libraries and the extension vireskill._core with CMake
(the repository's own build), then packages them with the pure-Python files.

The libraries are placed beside _core*.so and found through an $ORIGIN rpath;
the MuJoCo task suite and LIBERO's object assets are packaged under
vireskill/data/ (tasks, libero_assets). Each library is packaged once, under its SONAME. Environment:
VIRESKILL_BUILD_DIR (default build/python-package in the repository: reused,
so a second install is incremental), VIRESKILL_BUILD_JOBS (default: all cores),
VIRESKILL_CMAKE_ARGS (extra -D options).
"""
import glob
import os
import re
import shlex
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


class CMakeExtension(Extension):
    def __init__(self):
        super().__init__("vireskill._core", sources=[])


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build = os.environ.get("VIRESKILL_BUILD_DIR") or os.path.join(ROOT, "build", "python-package")
        jobs = os.environ.get("VIRESKILL_BUILD_JOBS") or str(os.cpu_count() or 2)
        configure = [
            "cmake", "-S", ROOT, "-B", build, "-DCMAKE_BUILD_TYPE=Release",
            f"-DPython_EXECUTABLE={sys.executable}", "-DVIRESKILL_BUILD_PYTHON=ON",
            "-DVIRESKILL_BUILD_TESTS=OFF", "-DVIRESKILL_BUILD_EXAMPLES=OFF", "-DVIRESKILL_BUILD_BENCHMARKS=OFF",
            # Every library finds the others beside it, wherever the package is installed.
            "-DCMAKE_BUILD_WITH_INSTALL_RPATH=ON", "-DCMAKE_INSTALL_RPATH=$ORIGIN",
        ] + shlex.split(os.environ.get("VIRESKILL_CMAKE_ARGS", ""))
        if shutil.which("ninja"):
            configure += ["-G", "Ninja"] if not os.path.exists(os.path.join(build, "CMakeCache.txt")) else []
        subprocess.check_call(configure)
        subprocess.check_call(["cmake", "--build", build, "--target", "vireskill_python", "-j", jobs])

        target = os.path.dirname(os.path.abspath(self.get_ext_fullpath(ext.name)))
        os.makedirs(target, exist_ok=True)
        built = os.path.join(build, "python", "vireskill")
        for so in glob.glob(os.path.join(built, "_core*.so")):
            shutil.copy2(so, target)
        # The shared libraries the extension links, once each: the real file
        # under the SONAME the extension asks for (libvireskill.so.0). A wheel
        # cannot hold symlinks, so copying the .so / .so.0 / .so.0.1.0 chain
        # would put three copies of every library in it.
        for name in ["src/libvireskill.so", "src/libvireskill_testing.so", "src/sim/libvireskill_mujoco.so"]:
            sonames = [p for p in glob.glob(os.path.join(build, name + ".*")) if re.search(r"\.so\.\d+$", p)]
            source = sonames[0] if sonames else os.path.join(build, name)
            if not os.path.exists(source):
                continue  # a build without that library (no MuJoCo)
            for old in glob.glob(os.path.join(target, os.path.basename(name) + "*")):
                os.remove(old)
            shutil.copy2(os.path.realpath(source), os.path.join(target, os.path.basename(source)))
        # Data the library reads at run time: the MuJoCo task suite and
        # LIBERO's object assets (vireskill/__init__.py points the library at them).
        for source, dest in [("tasks", "tasks"), ("libero_assets", "libero_assets")]:
            path = os.path.join(ROOT, "src", "sim", source)
            if os.path.isdir(path):
                shutil.copytree(path, os.path.join(target, "data", dest), dirs_exist_ok=True)


setup(
    ext_modules=[CMakeExtension()],
    cmdclass={"build_ext": CMakeBuild},
    package_dir={"": "."},
)
