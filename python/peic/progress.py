"""Progress and verbosity with one meaning in every peic program, Python and C++ alike::

    -q, --quiet     errors only: no progress, event or summary lines (stderr)
    (neither)       progress (a tqdm bar with its ETA on a terminal), events, summaries
    -v, --verbose   also the details: each program started, with its command line

What a program was asked to write (its files, a table on stdout) does not depend on them.
The C++ programs take the same flags (apps/common/cli.cpp, cli::verbosity()). In a script::

    ap = argparse.ArgumentParser(...)
    progress.add_arguments(ap)
    a = ap.parse_args()
    log = progress.Log(progress.verbosity(a), "plant-sweep")
    for item in log.bar(items, desc="variants"):
        log(f"{item}: done")           # a line above the bar (level 1)
        log.detail("the command ...")   # only with -v
"""
import sys
import time

QUIET, NORMAL, VERBOSE = 0, 1, 2


def add_arguments(parser):
    g = parser.add_mutually_exclusive_group()
    g.add_argument("-q", "--quiet", action="store_true", help="errors only: no progress, event or summary lines")
    g.add_argument("-v", "--verbose", action="store_true", help="also the details: each program started")


def verbosity(args):
    return QUIET if getattr(args, "quiet", False) else VERBOSE if getattr(args, "verbose", False) else NORMAL


def flags(level):
    """The flag that gives a child program (C++ or Python) this verbosity."""
    return ["--quiet"] if level <= QUIET else ["--verbose"] if level >= VERBOSE else []


class _NoBar:
    def __init__(self, iterable=None, total=None):
        self.iterable = iterable

    def __iter__(self):
        return iter(self.iterable)

    def update(self, n=1):
        pass

    def set_postfix_str(self, s):
        pass

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


class Log:
    """Lines by level (on stream: stderr unless given), time-stamped from the start, written above
    any bar; the bars go to stderr."""

    def __init__(self, level=NORMAL, name="", stream=None, stamp=True):
        self.level, self.name, self.stream, self.stamp = level, name, stream or sys.stderr, stamp
        self.t0 = time.monotonic()
        self._bars = 0

    def _write(self, msg):
        line = f"[{time.monotonic() - self.t0:7.1f} s] {msg}" if self.stamp else msg
        if self._bars:
            from tqdm import tqdm
            tqdm.write(line, file=self.stream)
        else:
            print(line, file=self.stream, flush=True)

    def __call__(self, msg):
        if self.level >= NORMAL:
            self._write(msg)

    def detail(self, msg):
        if self.level >= VERBOSE:
            self._write(msg)

    def bar(self, iterable=None, total=None, desc=None, unit="step"):
        """A tqdm bar with its ETA on stderr (drawn only on a terminal; nothing at -q)."""
        if self.level < NORMAL:
            return _NoBar(iterable, total)
        from tqdm import tqdm  # Debian: python3-tqdm
        log = self

        class Bar(tqdm):
            def close(self):
                if not getattr(self, "_peic_closed", False):
                    self._peic_closed = True
                    log._bars -= 1
                super().close()

        self._bars += 1
        return Bar(iterable, total=total, desc=desc, unit=unit, file=sys.stderr, disable=None, dynamic_ncols=True,
                   leave=False)
