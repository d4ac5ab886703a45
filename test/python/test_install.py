"""pip install . into a fresh venv, offline, with Debian's setuptools and pybind11
(--system-site-packages for numpy, scikit-learn, matplotlib, yaml, tqdm; --no-build-isolation
--no-index: nothing is downloaded), then, from another directory and without PYTHONPATH:
import peic is the venv's; the estimator, the plant and an experiment run over LCM work with
the programs and data inside the package; peic_experiment is on the venv's PATH; and mypy reads
the shipped stubs (py.typed, _peic.pyi): it finds a type error through them.

PEIC_BUILD_DIR is this build: setup.py builds there with CMake (nothing to do after ctest's
build) and copies what it built into the wheel."""
import os
import subprocess
import sys
import textwrap

REPO = os.environ["PEIC_SOURCE_DIR"]
BUILD = os.environ["PEIC_BUILD_DIR"]


def clean_env(**extra):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PEIC_BIN_DIR", "PEIC_DATA_DIR")}
    env.update(extra)
    return env


def test_pip_install_into_a_fresh_venv_works_offline_and_from_anywhere(tmp_path):
    venv = tmp_path / "venv"
    subprocess.run(["/usr/bin/python3", "-m", "venv", "--system-site-packages", str(venv)], check=True)
    py = str(venv / "bin" / "python")
    p = subprocess.run([py, "-m", "pip", "install", "--no-build-isolation", "--no-index", REPO], cwd=tmp_path,
                       capture_output=True, text=True, timeout=1200, env=clean_env(PEIC_BUILD_DIR=BUILD))
    assert p.returncode == 0, p.stdout + p.stderr
    print(p.stdout.strip().splitlines()[-1])
    work = tmp_path / "elsewhere"
    work.mkdir()
    code = textwrap.dedent("""
        import os, sys
        import numpy as np
        import peic, peic.experiment, peic.programs
        site = os.path.dirname(peic.__file__)
        assert site.startswith(sys.prefix), (site, sys.prefix)
        for f in ("py.typed", "_peic.pyi"):
            assert os.path.isfile(os.path.join(site, f)), f
        assert peic.programs.find("peic_plant").startswith(site)
        assert peic.programs.data_root() == os.path.join(site, "data")
        X = np.linspace(0, 3, 40)[:, None]
        gp = peic.GaussianProcess(restarts=1).fit(X, np.sin(X[:, 0]))
        assert gp.score(X, np.sin(X[:, 0])) > 0.99
        cfg = os.path.join(site, "data", "configs", "furuta_eic_physical.yaml")
        obs = peic.Plant(cfg).step(np.zeros(1))
        assert obs.t == 0.0025
        r = peic.experiment.run(cfg, "run", duration=2, figure=False, verbosity=0)
        assert not r["diverged"] and r["samples"] == 800, r
        print("installed:", site, "run:", r["e_abs_mean"])
    """)
    p = subprocess.run([py, "-c", code], cwd=work, capture_output=True, text=True, timeout=600, env=clean_env())
    assert p.returncode == 0, p.stdout + p.stderr
    print(p.stdout.strip())
    p = subprocess.run([str(venv / "bin" / "peic_experiment"), "--help"], cwd=work, capture_output=True, text=True,
                       env=clean_env())
    assert p.returncode == 0 and "peic_experiment run CONFIG.yaml" in p.stdout, p.stdout + p.stderr
    # the stubs are read: a wrong type through them is an error, and the stub itself parses
    (work / "typed.py").write_text("import numpy as np\nimport peic\n"
                                   "obs = peic.Plant('x.yaml').step(np.zeros(1))\n"
                                   "t: float = obs.t\nq: np.ndarray = obs.q\nwrong: str = obs.t\n")
    p = subprocess.run([py, "-c", "import sys; from mypy import api; out, err, rc = api.run(sys.argv[1:]); "
                                  "print(out, err); sys.exit(rc)", "typed.py"],
                       cwd=work, capture_output=True, text=True, timeout=600, env=clean_env())
    print(p.stdout.strip())
    assert p.returncode == 1 and "Found 1 error in 1 file" in p.stdout, p.stdout + p.stderr
    assert 'typed.py:6: error: Incompatible types in assignment (expression has type "float", variable has type ' \
           '"str")' in p.stdout, p.stdout
