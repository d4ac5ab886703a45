"""examples/*.ipynb run as a user runs them (nbclient, Debian python3-nbclient, the python3 kernel of
python3-ipykernel; each in a fresh directory) without an error, and show what they say they show:
Table I with the GP-EIC ahead of the model-based EIC, the cart-pole's GP-EIC ahead of its physical
model, peic's GP equal to scikit-learn's with the same kernel; every figure drawn."""
import os
import re

import nbformat
import pytest
from nbclient import NotebookClient

REPO = os.environ["PEIC_SOURCE_DIR"]


def run(name, tmp_path):
    nb = nbformat.read(os.path.join(REPO, "examples", f"{name}.ipynb"), as_version=4)
    NotebookClient(nb, timeout=900, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    text, images = [], 0
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            if out.get("output_type") == "stream":
                text.append(out["text"])
            elif out.get("output_type") in ("execute_result", "display_data"):
                text.append(out["data"].get("text/markdown", out["data"].get("text/plain", "")))
                images += "image/png" in out["data"]
    text = "\n".join(text)
    print(text)
    return text, images


def number(pattern, text):
    m = re.search(pattern, text)
    assert m, f"no {pattern!r} in the notebook's output"
    return [float(g) for g in m.groups()]


def test_table_i_notebook(tmp_path):
    text, images = run("table_i", tmp_path)
    assert images == 1
    for k in ("e1", "e2"):  # the paper's ordering: the GP-EIC with S^n1 ahead of the model-based EIC
        gp, model = number(rf"mean \|{k}\| ([0-9.]+) vs ([0-9.]+) rad", text)
        assert gp < 0.6 * model, (k, gp, model)
    assert text.count("| S^n") == 2 and "| Model-based |" in text
    assert os.path.isfile(tmp_path / "results" / "table_i.md") and not os.path.exists(tmp_path / "results" / "fig3.png")


def test_new_robot_notebook(tmp_path):
    text, images = run("new_robot", tmp_path)
    assert images == 1 and "failed: False" in text
    physical, gp = number(r"mean \|e_a\| \(m\): physical-model EIC ([0-9.]+), GP-EIC ([0-9.]+)", text)
    assert gp < physical
    physical_u, gp_u = number(r"mean \|e_u\| \(rad\): physical-model EIC ([0-9.]+), GP-EIC ([0-9.]+)", text)
    assert gp_u < physical_u


def test_gp_vs_sklearn_notebook(tmp_path):
    text, images = run("gp_vs_sklearn", tmp_path)
    assert images == 1
    dm, ds = number(r"max \|mean difference\| ([0-9.e+-]+), max \|std difference\| ([0-9.e+-]+)", text)
    assert dm <= 1e-9 and ds <= 1e-9
    ratio, = number(r"ratio scikit-learn/peic ([0-9.]+)", text)
    assert ratio > 0  # a measurement, shown; bench/python_gp_bench.py is the benchmark
    assert "pickled and back, same predictions: True" in text
    for sparse in ("none", "sod", "vfe"):
        r2, = number(rf"{sparse}\s*: R\^2 ([0-9.]+)", text)
        assert r2 > 0.95, (sparse, r2)
