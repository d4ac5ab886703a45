#!/usr/bin/python3
"""Writes PACKAGE_DIR/_peic.pyi, the type stubs of the compiled module peic._peic, with mypy's
stubgen (Debian python3-mypy) from the module in PACKAGE_DIR/.. (the build tree's package):

    python3 python/make_stubs.py build/python/peic

stubgen copies pybind11's signatures, whose Eigen types (numpy.ndarray[numpy.float64[m,1]],
flags.writeable) are not Python types: they become numpy.ndarray, and a property whose docstring
stubgen took for its type becomes Any, so that mypy reads the stub."""
import os
import re
import sys
import tempfile


def clean(text):
    # numpy.ndarray[...] with nested brackets -> numpy.ndarray
    out, i = [], 0
    key = "numpy.ndarray["
    while True:
        j = text.find(key, i)
        if j < 0:
            out.append(text[i:])
            break
        out.append(text[i:j] + "numpy.ndarray")
        depth, k = 1, j + len(key)
        while depth:
            depth += {"[": 1, "]": -1}.get(text[k], 0)
            k += 1
        i = k
    text = "".join(out)
    # a property's docstring taken for its type ("-> Per output: ...") -> Any
    text = re.sub(r"-> (.+?): \.\.\.$", lambda m: m.group(0) if not re.search(r"[^,] ", m.group(1))
                  else "-> Any: ...", text, flags=re.M)
    return re.sub(r"^import flags\n", "", text, flags=re.M)


def main(package_dir):
    from mypy import stubgen  # Debian: python3-mypy
    sys.path.insert(0, os.path.dirname(os.path.abspath(package_dir)))  # the package to describe, not an installed one
    with tempfile.TemporaryDirectory() as tmp:
        stubgen.main(["-m", "peic._peic", "-o", tmp, "--quiet"])
        with open(os.path.join(tmp, "peic", "_peic.pyi")) as f:
            text = clean(f.read())
    with open(os.path.join(package_dir, "_peic.pyi"), "w") as f:
        f.write(text)


if __name__ == "__main__":
    main(sys.argv[1])
