"""Where peic's programs and data are: the one place every module, script and test asks.

    peic.programs.find("peic_plant")        # the path of a built or installed program
    peic.programs.data_root()               # the directory with models/ and configs/

A program is looked for, in this order, in the directories given (a script's --bin),
$PEIC_BIN_DIR, the package's own bin/ (an installed wheel, ``pip install .``), the build tree
the package was built in (build/apps, build/bench) and PATH (``cmake --install``'s bin/).
The data root: $PEIC_DATA_DIR, the package's own data/ (a wheel), the source tree the
package was built from, or the install's share/peic.
"""
import os
import shutil

HERE = os.path.dirname(os.path.abspath(__file__))

try:  # written by the CMake build into build/python/peic (python/CMakeLists.txt)
    from ._paths import SOURCE_DIR, BINARY_DIR
except ImportError:  # the source tree's package: python/peic, two levels below the repository
    SOURCE_DIR = os.path.dirname(os.path.dirname(HERE))
    BINARY_DIR = os.path.join(SOURCE_DIR, "build")


class NotFound(RuntimeError):
    """A program or the data is nowhere peic looks; the message says what to do."""


def search_path(bin_dirs=()):
    """The directories find() looks in, in order."""
    dirs = [d for d in ([bin_dirs] if isinstance(bin_dirs, str) else list(bin_dirs or ())) if d]
    if os.environ.get("PEIC_BIN_DIR"):
        dirs.append(os.environ["PEIC_BIN_DIR"])
    dirs += [os.path.join(HERE, "bin"), os.path.join(BINARY_DIR, "apps"), os.path.join(BINARY_DIR, "bench")]
    return dirs


def find(name, bin_dirs=()):
    """The absolute path of program name (peic_plant, peic_controller, peic_bench, ...)."""
    for d in search_path(bin_dirs):
        p = os.path.join(d, name)
        if os.path.isfile(p) and os.access(p, os.X_OK):
            return os.path.realpath(p)
    p = shutil.which(name)
    if p:
        return os.path.realpath(p)
    raise NotFound(f"cannot find the program {name} (looked in {', '.join(search_path(bin_dirs))} and PATH): "
                   "build it (scripts/setup, or cmake --build build) or set PEIC_BIN_DIR")


def _is_data_root(d):
    return bool(d) and os.path.isdir(os.path.join(d, "models")) and os.path.isdir(os.path.join(d, "configs"))


def data_root():
    """The directory that holds models/ and configs/ (programs' --repo)."""
    candidates = [os.environ.get("PEIC_DATA_DIR"), os.path.join(HERE, "data"), SOURCE_DIR]
    candidates += [os.path.join(os.path.dirname(os.path.dirname(p)), "share", "peic")
                   for p in filter(None, [shutil.which("peic_plant")])]
    for d in candidates:
        if _is_data_root(d):
            return os.path.realpath(d)
    raise NotFound("cannot find peic's models/ and configs/: set PEIC_DATA_DIR to the repository "
                   "(or an install's share/peic)")
