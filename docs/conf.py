# Sphinx configuration of peic's documentation site (Debian's python3-sphinx, python3-breathe,
# python3-myst-parser). CMake builds it (target `docs`, ctest -R docs) with -W: a warning fails.
# The C++ API comes from Doxygen's XML (PEIC_DOXYGEN_XML), the Python API from the built package
# (PEIC_PYTHON_DIR: the build tree's python/, or an installed peic).
import os
import pathlib
import sys

from sphinx.util import logging

DOCS = pathlib.Path(__file__).resolve().parent
REPO = DOCS.parent
BUILD = pathlib.Path(os.environ.get("PEIC_BUILD_DIR", REPO / "build"))
sys.path.insert(0, os.environ.get("PEIC_PYTHON_DIR", str(BUILD / "python")))

project = "peic"
author = "the peic authors"
copyright = "the peic authors"
extensions = ["myst_parser", "breathe", "sphinx.ext.autodoc"]
source_suffix = {".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build"]
nitpicky = True  # a reference to a C++ or Python name that does not exist is a warning (an error under -W)
nitpick_ignore_regex = [
    ("py:class", r"(numpy\.)?(ndarray|float64|dtype)(\[.*\])?"),  # NumPy's types in pybind11's signatures
    ("py:class", r"m|n|k|flags\.\w+"),  # the shape and flags in pybind11's numpy.ndarray[numpy.float64[m, n], ...]
    ("py:class", r"numpy\.typing\..*|collections\.abc\..*|typing\..*|os\.PathLike.*|pathlib\..*"),
]

html_theme = "sphinx_rtd_theme"
html_title = "peic"
html_static_path = []

myst_heading_anchors = 3  # [text](page.md#a-heading) links resolve

breathe_projects = {"peic": os.environ.get("PEIC_DOXYGEN_XML", str(BUILD / "docs" / "doxygen" / "xml"))}
breathe_default_project = "peic"
breathe_default_members = ("members",)
breathe_show_include = False  # its link would point at a file page; the headers are named on the API page
nitpick_ignore_regex += [  # C++ names that are not peic's: the libraries' and LCM's generated types
    ("cpp:identifier", r"(Eigen|ceres|std|YAML|nlohmann|lcm)(::.*)?|mj[A-Z]\w*|lcmt_\w+|timespec|pid_t"),
    # a template argument of a std:: type (std::unique_ptr<gp::LocalGpModel>) is looked up outside its scope
    ("cpp:identifier", r"gp::(GpModel|LocalGpModel)"),
    # so is an array bound that is the class's own constant (ExitReport::events[kEventsKept])
    ("cpp:identifier", r"k(EventsKept|OutagesKept)"),
]

autodoc_member_order = "bysource"
autodoc_typehints = "signature"


