"""pip install . (pyproject.toml): the package peic from python/peic with, built by CMake in
$PEIC_BUILD_DIR (default build/; configured there if it has no CMakeCache.txt), its compiled
module peic._peic and its type stubs (_peic.pyi), the programs (peic/bin: peic.programs finds
them) and the robots and experiments (peic/data: models/, configs/)."""
import glob
import os
import re
import shutil
import subprocess

from setuptools import setup
from setuptools.command.build_py import build_py
from setuptools.dist import Distribution

HERE = os.path.dirname(os.path.abspath(__file__))
BUILD = os.path.abspath(os.environ.get("PEIC_BUILD_DIR") or os.path.join(HERE, "build"))
PROGRAMS = ["peic_plant", "peic_controller", "peic_learn", "peic_error_bound", "peic_replay", "peic_closed_loop",
            "peic_design", "peic_gp", "peic_model_info", "peic_lcm_log", "peic_lcm_inject", "peic_lcm_fault_proxy"]


def version():
    with open(os.path.join(HERE, "CMakeLists.txt")) as f:
        return re.search(r"project\(peic VERSION (\S+)", f.read()).group(1)


class BuildWithCMake(build_py):
    """The pure-Python modules as setuptools copies them, then what CMake builds."""

    def run(self):
        super().run()
        if not os.path.exists(os.path.join(BUILD, "CMakeCache.txt")):
            subprocess.run(["cmake", "-S", HERE, "-B", BUILD, "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release"], check=True)
        subprocess.run(["cmake", "--build", BUILD, "--target", "peic_python", *PROGRAMS], check=True)
        pkg = os.path.join(self.build_lib, "peic")
        compiled = glob.glob(os.path.join(BUILD, "python", "peic", "_peic*.so"))
        if len(compiled) != 1:
            raise RuntimeError(f"expected one compiled module in {BUILD}/python/peic, found {compiled}")
        for f in compiled + glob.glob(os.path.join(BUILD, "python", "peic", "_peic.pyi")):
            shutil.copy2(f, pkg)
        os.makedirs(os.path.join(pkg, "bin"), exist_ok=True)
        for p in PROGRAMS:
            shutil.copy2(os.path.join(BUILD, "apps", p), os.path.join(pkg, "bin", p))
        for d in ("models", "configs"):
            shutil.copytree(os.path.join(HERE, d), os.path.join(pkg, "data", d), dirs_exist_ok=True)


class BinaryDistribution(Distribution):
    def has_ext_modules(self):  # a compiled module inside: a platform wheel
        return True


work = os.path.join(BUILD, "python-wheel")  # setuptools' own build and egg-info, out of the source tree
os.makedirs(work, exist_ok=True)
setup(version=version(), distclass=BinaryDistribution, cmdclass={"build_py": BuildWithCMake},
      options={"build": {"build_base": work}, "egg_info": {"egg_base": work}})
