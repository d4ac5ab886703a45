"""peic: GP-enhanced EIC/PEIC control of underactuated balance robots (Han & Yi).

The compiled module ``peic._peic`` (the CMake build, or ``pip install .``):

* GP models: ``peic.fit(X, Y, ...)``, ``peic.GpModel.load(path)``, ``.save``,
  ``.predict(X) -> (mean, var)``, ``.predict_cov``, ``.export_header``; and
  ``peic.GaussianProcess``, the scikit-learn estimator over them (exact, SoD, VFE);
* dynamics: ``peic.physical_model(urdf, robot)``, ``peic.nominal_model(name, robot)``,
  ``.mass(q)``, ``.bias(q, qd)``;
* control: ``peic.Controller(config, gp_model=...)``, ``.step(t, q, qd) -> u``, ``.bem``;
* the plant: ``peic.Plant(config)``, ``.reset()``, ``.step(u)`` (the sensor reading and
  the true state, one control period on);
* runs: ``peic.run_closed_loop(config, ...)`` (a dict of arrays), ``peic.learn(config, ...)``,
  ``peic.error_stats(t, e, ...)`` (Table I's statistics).

Pure Python: ``peic.experiment`` (the paper's experiments over LCM as functions returning
data; the program peic_experiment), ``peic.figures``, ``peic.launch`` (the processes of a
run), ``peic.programs`` (where the built programs are), ``peic.progress`` (-q / -v and
progress bars).

Errors are ``peic.Error`` (``peic.FileError`` for a file: its message names the file
and the key at fault) and ``ValueError`` for arrays of the wrong shape.
"""
_COMPILED = ("__version__", "Error", "FileError", "GpModel", "fit", "kernel_isa", "DynamicsModel", "physical_model",
             "nominal_model", "Controller", "Plant", "Observation", "run_closed_loop", "learn", "error_stats",
             "GaussianProcess")
try:
    from ._peic import (  # noqa: F401
        __version__, Error, FileError, GpModel, fit, kernel_isa, DynamicsModel, physical_model, nominal_model,
        Controller, Plant, Observation, run_closed_loop, learn, error_stats)
    from .gaussian_process import GaussianProcess  # noqa: F401
except ImportError as _e:  # the pure-Python part (peic.launch) works without the compiled module
    _why = str(_e)

    def __getattr__(name):
        if name in _COMPILED:
            raise ImportError(f"peic.{name} needs the compiled module peic._peic, which did not load ({_why}): "
                              "build peic with CMake (scripts/setup) and put build/python on PYTHONPATH, "
                              "or install it (pip install . or cmake --install)")
        raise AttributeError(f"module 'peic' has no attribute '{name}'")  # a submodule (launch) still imports
