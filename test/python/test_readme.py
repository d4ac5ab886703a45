"""README "Python": every example runs as written (from the repository root, its /tmp/ files in a
fresh directory) and prints what the README shows: exactly but for the GP-EIC's figure, within
20 % (its GP kernels are chosen for the CPU and differ by rounding, docs/results.md)."""
import os
import pathlib
import re
import subprocess
import sys

REPO = os.environ["PEIC_SOURCE_DIR"]


def examples():
    """(code, shown output) of each python block of the section and the output block after it."""
    text = pathlib.Path(REPO, "README.md").read_text()
    section = text.split("\n## Python\n", 1)[1].split("\n## ", 1)[0]
    for block in section.split("```python\n")[1:]:
        code, rest = block.split("```", 1)
        yield code, rest.split("```\n", 1)[1].split("```", 1)[0]


def test_readme_python_example_runs_as_written(tmp_path):
    blocks = list(examples())
    assert len(blocks) == 2
    for code, shown in blocks:
        check(code, shown, tmp_path)
    assert (tmp_path / "furuta_e1.png").stat().st_size > 10000
    assert (tmp_path / "furuta_n1.gpm").exists()


def check(code, shown, tmp_path):
    p = subprocess.run([sys.executable, "-c", code.replace("/tmp/", f"{tmp_path}/")], cwd=REPO,
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    printed = p.stdout.splitlines()
    want = shown.strip().splitlines()
    assert len(printed) == len(want), p.stdout
    for w, g in zip(want, printed):
        print(f"README {w!r}, here {g!r}")
        if w.startswith("GP-EIC"):
            a, b = (float(re.search(r"\d+\.\d+", x).group()) for x in (w, g))
            assert w.split(":")[0] == g.split(":")[0] and abs(b - a) <= 0.2 * a, (w, g)
        else:
            assert g == w
