"""pip install . / pip wheel . : the Python module endocast (docs/python.md).

The extension is built by the project's own CMake (python/CMakeLists.txt) with Debian's
pybind11 and nothing downloaded; the C++ library's packaging is unchanged. There is no
pyproject.toml on purpose: pip then builds with the installed setuptools instead of fetching
one into an isolated environment, so the install works offline.
"""

import os
import re
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = os.path.dirname(os.path.abspath(__file__))


def version():
    with open(os.path.join(ROOT, "CMakeLists.txt")) as f:
        return re.search(r"project\(endocast VERSION ([0-9.]+)", f.read()).group(1)


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        if shutil.which("cmake") is None:
            raise RuntimeError("endocast: building the Python module needs cmake (apt-get install cmake)")
        build = os.path.abspath(os.path.join(self.build_temp, "cmake"))
        os.makedirs(build, exist_ok=True)
        subprocess.check_call(["cmake", "-S", ROOT, "-B", build, "-DCMAKE_BUILD_TYPE=Release", "-DENDOCAST_BUILD_TESTS=OFF",
                               "-DENDOCAST_BUILD_DEMO=OFF", "-DENDOCAST_BUILD_BENCHMARKS=OFF", "-DENDOCAST_BUILD_PYTHON=ON",
                               "-DPython3_EXECUTABLE=" + sys.executable])
        subprocess.check_call(["cmake", "--build", build, "--target", "_endocast", "--parallel", str(os.cpu_count() or 1)])
        built = [n for n in os.listdir(os.path.join(build, "python", "endocast")) if n.startswith("_endocast") and n.endswith(".so")]
        if not built:
            raise RuntimeError("endocast: CMake did not build the extension (is pybind11-dev installed?)")
        target = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        shutil.copyfile(os.path.join(build, "python", "endocast", built[0]), target)


setup(
    name="endocast",
    version=version(),
    description="CT colonography surface analysis and tagged-material cleansing (Russ et al. 2010), from Python",
    packages=["endocast"],
    package_dir={"": "python"},
    package_data={"endocast": ["_endocast.pyi", "py.typed"]},
    ext_modules=[Extension("endocast._endocast", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    python_requires=">=3.9",
    install_requires=["numpy"],
    extras_require={"cohort": ["distributed"]},
    zip_safe=False,
)
