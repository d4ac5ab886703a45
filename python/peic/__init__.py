"""peic: GP-enhanced EIC/PEIC control of underactuated balance robots (Han & Yi).

``peic.launch`` starts and tears down the processes of a run over LCM (pure Python).
The rest comes from the compiled module ``peic._peic`` (built by the CMake build;
from the build tree: ``PYTHONPATH=build/python``):

* GP models: ``peic.fit(X, Y, ...)``, ``peic.GpModel.load(path)``, ``.save``,
  ``.predict(X) -> (mean, var)``, ``.export_header``;
* dynamics: ``peic.physical_model(urdf, robot)``, ``peic.nominal_model(name, robot)``,
  ``.mass(q)``, ``.bias(q, qd)``;
* control: ``peic.Controller(config, gp_model=...)``, ``.step(t, q, qd) -> u``, ``.bem``;
* runs: ``peic.run_closed_loop(config, ...)`` (a dict of arrays), ``peic.learn(config, ...)``.

Errors are ``peic.Error`` (``peic.FileError`` for a file: its message names the file
and the key at fault) and ``ValueError`` for arrays of the wrong shape.
"""
_COMPILED = ("__version__", "Error", "FileError", "GpModel", "fit", "kernel_isa", "DynamicsModel", "physical_model",
             "nominal_model", "Controller", "run_closed_loop", "learn")
try:
    from ._peic import (  # noqa: F401
        __version__, Error, FileError, GpModel, fit, kernel_isa, DynamicsModel, physical_model, nominal_model,
        Controller, run_closed_loop, learn)
except ImportError as _e:  # the pure-Python part (peic.launch) works without the compiled module
    _why = str(_e)

    def __getattr__(name):
        if name in _COMPILED:
            raise ImportError(f"peic.{name} needs the compiled module peic._peic, which did not load ({_why}): "
                              "build peic with CMake (scripts/setup) and put build/python on PYTHONPATH, "
                              "or install it (cmake --install)")
        raise AttributeError(f"module 'peic' has no attribute '{name}'")  # a submodule (launch) still imports
