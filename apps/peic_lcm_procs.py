"""Starting LCM processes for one run: a private URL, and waiting until the
logger records and the controller listens (a loaded machine can take a while
to start either, and a late one misses the first states)."""

import os
import random
import socket
import struct
import time

GROUP = "239.255.76.67"
# 2 MB socket buffer: lcm-logger, descheduled for 100 ms on a loaded machine,
# otherwise drops packets at Linux's 208 KB default (net.core.rmem_max caps it).
RECV_BUF = 2 * 1024 * 1024


def free_port():
    """A UDP port for this run's LCM URL (so parallel runs do not cross-talk)."""
    for _ in range(100):
        port = random.randint(20000, 60000)
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            s.bind(("", port))
            return port
        except OSError:
            continue
        finally:
            s.close()
    raise RuntimeError("no free UDP port for LCM")


def url(port):
    return f"udpm://{GROUP}:{port}?ttl=0&recv_buf_size={RECV_BUF}"


def logger_command(lcm_url, path):
    return ["lcm-logger", f"--lcm-url={lcm_url}", "--flush-interval=10", "-f", path]


def wait_for_logger(logger, path, port, timeout=20.0):
    """Publishes PEIC_PROBE (an LCM small message, packed by hand) until the
    lcm-logger process has written something to path."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
    s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
    deadline = time.monotonic() + timeout
    seq = 0
    try:
        while time.monotonic() < deadline:
            s.sendto(struct.pack(">II", 0x4C433032, seq) + b"PEIC_PROBE\0", (GROUP, port))
            seq += 1
            time.sleep(0.02)
            if os.path.exists(path) and os.path.getsize(path) > 0:
                return
            if logger.poll() is not None:
                raise RuntimeError(f"lcm-logger exited with {logger.returncode}")
    finally:
        s.close()
    raise RuntimeError(f"lcm-logger recorded nothing on port {port} within {timeout:g} s")


def wait_for_controller(ctl, log_path, timeout=20.0):
    """peic_controller prints its law line (... trigger ...) once subscribed,
    just before its loop. Returns False when it exited instead."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with open(log_path) as f:
            if ", trigger " in f.read():
                return True
        if ctl.poll() is not None:
            return False
        time.sleep(0.01)
    raise RuntimeError(f"peic_controller did not start within {timeout:g} s: see {log_path}")
