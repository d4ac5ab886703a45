#!/usr/bin/env python3
"""Writes the gp_model seed corpus (corpus/gp_model/*.gpm): small, consistent GP
model files in the layout of include/peic/gp/model_file.hpp (synthetic numbers:
positive hyperparameters, lower-triangular variance factors). Run from test/fuzz/."""
import random
import struct


def fnv1a64(b):
    h = 1469598103934665603
    for c in b:
        h = ((h ^ c) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    return h


def text(x):
    x = x.encode()
    return struct.pack('<I', len(x)) + x


def doubles(*v):
    return struct.pack('<%dd' % len(v), *v)


def payload(inputs, outputs, sparse, flags, M, rng):
    """A single GP's payload (format version 1's whole payload)."""
    nx = len(inputs)
    p = struct.pack('<IIIIq', nx, len(outputs), sparse, flags, 40)
    for n in inputs + outputs:
        p += text(n)
    p += doubles(*[0.1 * i for i in range(nx)]) + doubles(*[1.0 + i for i in range(nx)])
    for o in outputs:
        ls = [0.5 + 0.3 * i for i in range(nx)]
        # name, lengthscales, signal_var, noise_var, prior_mean, jitter, LML, M
        p += text(o) + doubles(*ls) + doubles(1.3, 0.01, 0.2 if flags & 2 else 0.0, 1e-10, -12.5)
        p += struct.pack('<I', M) + doubles(*[1 / v for v in ls])
        p += doubles(*[rng.uniform(-2, 2) for _ in range(M * nx)])  # basis, column-major
        p += doubles(*[rng.uniform(-1, 1) for _ in range(M)])       # alpha
        F = [0.0] * (M * M)                                          # var_factor, column-major, lower
        for c in range(M):
            for r in range(c, M):
                F[c * M + r] = rng.uniform(0.1, 1.0) if r == c else rng.uniform(-0.3, 0.3)
        p += doubles(*F)
    return p


def write(path, version, p):
    header = b'PEICGPM\n' + struct.pack('<IIQQ', version, 0, len(p), fnv1a64(p))
    with open(path, 'wb') as f:
        f.write(header + p)


def model(path, inputs, outputs, sparse, flags, M, rng):
    write(path, 1, payload(inputs, outputs, sparse, flags, M, rng))


def local_model(path, inputs, outputs, K, L, M, rng):
    """Format version 2, kind 1: local GP experts (include/peic/gp/model_file.hpp)."""
    nx = len(inputs)
    p = struct.pack('<IIII', 1, K, L, nx) + doubles(*[0.5 + i for i in range(nx)])
    p += doubles(*[rng.uniform(-1, 1) for _ in range(K * nx)])  # centers, column-major
    for _ in range(K):
        e = payload(inputs, outputs, 2, 3, M, rng)
        p += struct.pack('<Q', len(e)) + e
    write(path, 2, p)


if __name__ == '__main__':
    rng = random.Random(1)
    model('corpus/gp_model/exact_2in_2out.gpm', ['q', 'qd'], ['ha', 'hu'], 0, 0, 4, rng)
    model('corpus/gp_model/sod_2in_1out.gpm', ['q', 'qd'], ['hu'], 1, 3, 3, rng)
    model('corpus/gp_model/vfe_3in_1out.gpm', ['q1', 'q2', 'qd1'], ['tau'], 2, 1, 2, rng)
    local_model('corpus/gp_model/local_2in_2out.gpm', ['q', 'qd'], ['ha', 'hu'], 3, 2, 3, rng)
