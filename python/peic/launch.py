"""Starting the processes of one run over LCM, and tearing every one down.

    with launch.Run(workdir) as run:
        run.start_logger(run.files["lcmlog"])
        ctl = run.start("controller", [peic_controller, "--config", cfg, "--lcm-url", run.url, ...])
        plant = run.start("plant", [peic_plant, ...], wait_ready=False)
        run.wait("plant")            # the plant ends the run
        run.wait("controller", 10)   # ... and the controller follows it (end-of-run state)

* The run gets an LCM URL of its own (a UDP port reserved for the run's
  lifetime, ttl=0), so parallel runs never cross-talk.
* Readiness, not sleeps: each peic program is started with --ready-file and
  start() returns once that file exists (the program is subscribed and in its
  loop); lcm-logger is ready once it has recorded a probe message.
* Points in a run, not sleeps: wait_message() returns once a message on a
  channel of the run's URL satisfies a condition (for example, a command that
  answers state 800: the run is 2 s in, on the plant's clock). It only waits:
  a datagram it misses is followed by the next.
* Teardown in ``finally``: on leaving the block — normally, by an exception,
  Ctrl-C (SIGINT) or SIGTERM — every child still running is stopped in reverse
  start order (its stop signal, then SIGKILL after a timeout), so no peic
  process or lcm-logger outlives the run.
"""

import os
import signal
import socket
import struct
import subprocess
import threading
import time

GROUP = "239.255.76.67"
# lcm-logger, descheduled for 100 ms on a loaded machine, would drop packets at
# Linux's 208 KB default socket buffer (net.core.rmem_max caps this).
RECV_BUF = 2 * 1024 * 1024
_IP_MULTICAST_ALL = 49  # Linux: deliver only the groups this socket joined


class LaunchError(RuntimeError):
    """A child failed to start (exited, or not ready in time); the message names its log."""


def url(port):
    return f"udpm://{GROUP}:{port}?ttl=0&recv_buf_size={RECV_BUF}"


def port_of(lcm_url):
    """The UDP port of a udpm:// URL on peic's group (the one a listener of this module joins)."""
    import urllib.parse
    u = urllib.parse.urlsplit(lcm_url)
    if u.scheme != "udpm" or u.hostname != GROUP or u.port is None:
        raise ValueError(f"LCM URL {lcm_url!r}: expected udpm://{GROUP}:PORT[?options]")
    return u.port


class PortReservation:
    """A UDP port held for one run: bound with SO_REUSEADDR, so LCM (which binds its
    multicast port the same way) can share it while a second run's probe, which binds
    without it, finds the port taken."""

    def __init__(self):
        for _ in range(200):
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            try:
                s.bind(("", 0))  # an ephemeral port no one holds
                port = s.getsockname()[1]
            finally:
                s.close()
            r = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            r.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            try:
                r.setsockopt(socket.IPPROTO_IP, _IP_MULTICAST_ALL, 0)
                r.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
                r.bind(("", port))
            except OSError:
                r.close()
                continue
            self.port, self._sock = port, r
            return
        raise LaunchError("no free UDP port for LCM")

    def release(self):
        if self._sock is not None:
            self._sock.close()
            self._sock = None


def free_port():
    """A port free now (not reserved): for a caller that holds it some other way."""
    r = PortReservation()
    r.release()
    return r.port


class _Subscriber:
    """A plain UDP multicast listener on the LCM group and a port: (channel, data) of each LCM
    small message (magic LC02) it gets; fragmented ones (LC03, larger than peic's) are skipped."""

    def __init__(self, port):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.setsockopt(socket.IPPROTO_IP, _IP_MULTICAST_ALL, 0)
        s.bind(("", port))
        s.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP,
                     socket.inet_aton(GROUP) + socket.inet_aton("0.0.0.0"))
        self._sock = s

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._sock.close()
        return False

    def receive(self, timeout):
        self._sock.settimeout(timeout)
        try:
            pkt = self._sock.recv(65536)
        except socket.timeout:
            return None
        if len(pkt) < 9 or struct.unpack_from(">I", pkt)[0] != 0x4C433032:
            return None
        end = pkt.find(b"\0", 8)
        if end < 0:
            return None
        return pkt[8:end].decode(errors="replace"), pkt[end + 1:]


def _sequence_at_least(data, sequence):
    return len(data) >= 24 and struct.unpack_from(">q", data, 16)[0] >= sequence


def sequence_of(data):
    """The sequence of a peic message (state, command or status): after the fingerprint and utime."""
    return struct.unpack_from(">q", data, 16)[0]


def wait_message(port, channel, condition=lambda data: True, timeout=30.0, check=lambda: None):
    """Waits until a message on channel at port (a URL's, port_of) satisfies condition(data), data being
    the LCM-encoded message (fingerprint first); returns data. TimeoutError after timeout s; check() is
    called between datagrams (to raise when a process of the run ended). It only waits: a datagram it
    misses is followed by the next."""
    with _Subscriber(port) as sub:
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no message on {channel} (port {port}) as waited for within {timeout:g} s")
            got = sub.receive(min(left, 0.1))
            if got is not None and got[0] == channel and condition(got[1]):
                return got[1]
            check()


def wait_sequence(port, channel, sequence, timeout=30.0, check=lambda: None):
    """wait_message for a peic message on channel whose sequence is at least sequence; returns it."""
    return sequence_of(wait_message(port, channel, lambda d: _sequence_at_least(d, sequence), timeout, check))


class Child:
    def __init__(self, name, proc, log_path, stop_signal):
        self.name, self.proc, self.log_path, self.stop_signal = name, proc, log_path, stop_signal

    @property
    def returncode(self):
        return self.proc.poll()

    def log_tail(self, lines=5):
        try:
            with open(self.log_path, errors="replace") as f:
                return "".join(f.readlines()[-lines:]).rstrip()
        except (OSError, TypeError):
            return ""


def _stop(child, timeout):
    p = child.proc
    if p.poll() is None:
        try:
            p.send_signal(child.stop_signal)
            p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
        except ProcessLookupError:
            pass
    return p.returncode


class Run:
    """The processes of one run (see the module's text)."""

    def __init__(self, workdir, stop_timeout=10.0, ready_timeout=30.0, lcm_url=None):
        """lcm_url: run on that URL (one the caller chose, to watch the run) instead of a private one."""
        self.workdir = workdir
        os.makedirs(workdir, exist_ok=True)
        self.stop_timeout, self.ready_timeout = stop_timeout, ready_timeout
        self.children = {}
        self._order = []
        self._logs = []
        self._ports = []
        self._old_sigterm = None
        self.port, self.url = (port_of(lcm_url), lcm_url) if lcm_url else self.new_url()

    def new_url(self):
        """Another private URL for this run (e.g. the plant's side of a fault proxy)."""
        r = PortReservation()
        self._ports.append(r)
        return r.port, url(r.port)

    # -- context manager: teardown in finally, SIGTERM as an exception --
    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            def on_term(signum, frame):
                raise KeyboardInterrupt(f"signal {signum}")
            self._old_sigterm = signal.signal(signal.SIGTERM, on_term)
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close()
        return False

    def close(self):
        try:
            for name in reversed(self._order):
                _stop(self.children[name], self.stop_timeout)
        finally:
            for f in self._logs:
                f.close()
            self._logs = []
            for r in self._ports:
                r.release()
            if self._old_sigterm is not None:
                signal.signal(signal.SIGTERM, self._old_sigterm)
                self._old_sigterm = None

    # -- starting --
    def _popen(self, name, argv, log_path, stop_signal):
        if name in self.children:
            raise ValueError(f"a child named {name!r} was started already")
        log = open(log_path, "w") if log_path else subprocess.DEVNULL
        if log_path:
            self._logs.append(log)
        try:
            proc = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        except OSError as e:
            raise LaunchError(f"cannot start {name} ({argv[0]}): {e}") from e
        child = Child(name, proc, log_path, stop_signal)
        self.children[name] = child
        self._order.append(name)
        return child

    def start(self, name, argv, log_path=None, wait_ready=True, stop_signal=signal.SIGTERM):
        """Starts a peic program with --ready-file; with wait_ready, returns once it is ready
        (LaunchError if it exits first or is not ready within ready_timeout)."""
        log_path = log_path or os.path.join(self.workdir, f"{name}.log")
        ready = os.path.join(self.workdir, f"{name}.ready")
        if os.path.exists(ready):
            os.remove(ready)
        child = self._popen(name, list(argv) + ["--ready-file", ready], log_path, stop_signal)
        child.ready_file = ready
        if wait_ready:
            self.wait_ready(name)
        return child

    def wait_ready(self, name):
        child = self.children[name]
        deadline = time.monotonic() + self.ready_timeout
        while not os.path.exists(child.ready_file):
            if child.proc.poll() is not None:
                raise LaunchError(f"{name} exited at start ({child.proc.returncode}): {child.log_tail()}"
                                  f" (log: {child.log_path})")
            if time.monotonic() > deadline:
                raise LaunchError(f"{name} was not ready within {self.ready_timeout:g} s (log: {child.log_path})")
            time.sleep(0.005)
        return child

    def start_logger(self, path, lcm_url=None, port=None):
        """lcm-logger recording this run's URL into path; ready once it recorded a probe."""
        lcm_url, port = lcm_url or self.url, port or self.port
        child = self._popen("lcm-logger", ["lcm-logger", f"--lcm-url={lcm_url}", "--flush-interval=10", "-f", path],
                            None, signal.SIGINT)
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
        s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
        deadline = time.monotonic() + self.ready_timeout
        seq = 0
        try:
            while True:
                # an LCM small message on channel PEIC_PROBE, packed by hand
                s.sendto(struct.pack(">II", 0x4C433032, seq) + b"PEIC_PROBE\0", (GROUP, port))
                seq += 1
                time.sleep(0.02)
                if os.path.exists(path) and os.path.getsize(path) > 0:
                    return child
                if child.proc.poll() is not None:
                    raise LaunchError(f"lcm-logger exited at start ({child.proc.returncode})")
                if time.monotonic() > deadline:
                    raise LaunchError(f"lcm-logger recorded nothing on port {port} within {self.ready_timeout:g} s")
        finally:
            s.close()

    # -- waiting and stopping --
    def wait_message(self, channel, condition=lambda data: True, timeout=None, port=None):
        """Waits until a message on channel of this run's URL (or port) satisfies condition(data),
        data being the LCM-encoded message (fingerprint first); returns data. TimeoutError after
        timeout (default ready_timeout) s, LaunchError if a child exits meanwhile."""
        def check_children():
            for name, child in self.children.items():
                if child.proc.poll() is not None:
                    raise LaunchError(f"{name} exited ({child.proc.returncode}) while waiting for {channel}: "
                                      f"{child.log_tail()}")
        return wait_message(port or self.port, channel, condition,
                            self.ready_timeout if timeout is None else timeout, check_children)

    def wait_sequence(self, channel, sequence, timeout=None, port=None):
        """Waits for a peic message (state, command or status: utime and sequence after the
        fingerprint) on channel whose sequence is at least sequence; returns that sequence."""
        return sequence_of(self.wait_message(channel, lambda d: _sequence_at_least(d, sequence), timeout, port))

    def wait(self, name, timeout=None):
        """Waits for a child to exit; returns its exit status, or None on timeout."""
        try:
            return self.children[name].proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None

    def stop(self, name, timeout=None):
        """Stops one child now (its stop signal, SIGKILL after the timeout); returns its exit status."""
        return _stop(self.children[name], self.stop_timeout if timeout is None else timeout)
