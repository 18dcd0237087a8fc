"""The plain tick of a plane robot under a built-in law, written once for two engines.

Plain Python runs these functions as they are (``agents.mind_one``: the agent's tick
before its compiled tick is loaded, and whenever it cannot be used); numba compiles the
very same source into one call per perception (``agents.tick_compiled``). One source
means the two paths cannot drift apart, and the arithmetic is ``mind.control``'s for
N = 1, operation for operation, so both are bit-identical to the vectorized controller
and the batch kernel (tests/test_tick_codec.py, tests/test_tick_compiled.py).

- :func:`pair_builtin`: the Lennard-Jones or Newtonian magnitude (``agents.laws``).
- :func:`plane_command`: the controller (Fig 3.4) from one robot's sensed values.
- :func:`answer_record`: read, validate and answer one perception record
  (``agents.protocol.tick``) into the robot's action record, or say it cannot
  (anything it does not handle falls back to the Python path, which has the last word
  on validity and its error messages). Meant to be compiled: it loops over bytes.

Nothing here imports numba, and every limit of the wire comes in as an argument, not a
global: numba's cache sees changes to this file only, so a compiled constant from
another module could go stale.
"""

from __future__ import annotations

import math

SQRT2 = math.sqrt(2.0)
LJ = 1  # agents.genome.LENNARD_JONES (a test holds the two equal)

# ints of plane_command: law, formation is square, safety zone, goal model
I_LAW, I_SQUARE, I_SAFETY, I_GOAL = 0, 1, 2, 3
# reals of plane_command: desired R, obstacle margin, dt, mass, vmax
R_DESIRED, R_MARGIN, R_DT, R_MASS, R_VMAX = 0, 1, 2, 3, 4
# answer_record's ints go on: the robot's spin and id, the wire's limits
# (agents.tick_compiled.robot_ints), then the run's UTF-8 bytes one per int
I_SPIN, I_ID = 4, 5
L_MESSAGE, L_ID, L_TICK, L_NEIGHBOURS, L_OBSTACLES, L_RUN, L_CMD_AT, L_TICK_AT = range(6, 14)
I_RUN = 14
HEAD = 36  # bytes of the perception header (agents.protocol.tick.PERCEPTION.size)
FLAG_ACTIVE = 8  # agents.protocol.messages.FLAG_ACTIVE (a test holds the two equal)


def pair_builtin(law, g, base, r, desired):
    """The pair magnitude of a built-in law (``agents.laws.pair_magnitude`` at one
    distance): Lennard-Jones (``law == 1``) or Newtonian; ``g`` the rules."""
    if law == LJ:
        eps = g[base]
        c = g[base + 1]
        d = g[base + 2]
        fmax = g[base + 3]
        inv = 1.0 / r
        q = desired * inv
        q2 = q * q
        q6 = q2 * q2 * q2
        q12 = q6 * q6
        f = 24.0 * eps * (2.0 * d * q12 - c * q6) * inv
    else:
        big_g = g[base]
        p = g[base + 1]
        fmax = g[base + 2]
        mag = big_g / math.pow(r, p)
        f = mag if r < desired else -mag
    return min(max(f, -fmax), fmax)


def plane_command(ints, reals, g, spin, vg, rrel, r0, rid, rspin, k, orel, o0, orad, d0, m,
                  active):
    """The command ``(vx, vy)`` of one plane robot.

    ``ints`` (law, square, safety zone, goal model) and ``reals`` (desired, margin, dt,
    mass, vmax): the mind's configuration; ``g`` the rules; ``vg`` ``(vx, vy, gx, gy)``
    the velocity and the goal's offset; the ``k`` neighbours' offsets at
    ``rrel[r0 + 2j]``, ids ``rid[j]`` (-1: an empty slot) and spins ``rspin[j]``; the
    ``m`` obstacles' offsets at ``orel[o0 + 2j]`` and radii ``orad[d0 + j]`` (0: empty).
    The order of every operation is ``mind.control``'s (so bit-identical)."""
    law = ints[I_LAW]
    newtonian = law != LJ
    block = 3 if newtonian else 4
    desired0 = reals[R_DESIRED]
    fx = 0.0
    fy = 0.0
    for j in range(k):
        x = rrel[r0 + 2 * j]
        y = rrel[r0 + 2 * j + 1]
        r = math.sqrt(x * x + y * y)
        ok = rid[j] >= 0 and r > 0.0
        rs = r if ok else 1.0
        desired = desired0
        if ints[I_SQUARE] and rspin[j] == spin:  # SQUARE: like spins at sqrt 2 R
            desired = SQRT2 * desired0
        f = 0.0
        if ok:
            f = pair_builtin(law, g, 0, rs, desired)
            if newtonian and not (rs <= 1.5 * desired):
                f = 0.0
        s = f * (1.0 / rs)
        fx = fx - s * x
        fy = fy - s * y
    for j in range(m):
        radius = orad[d0 + j]
        x = orel[o0 + 2 * j]
        y = orel[o0 + 2 * j + 1]
        r = math.sqrt(x * x + y * y)
        ok = radius > 0.0 and r > 0.0
        rs = r if ok else 1.0
        f = 0.0
        if ok:
            f = max(pair_builtin(law, g, block, rs, radius + reals[R_MARGIN]), 0.0)
            inner = radius + 10.0 if ints[I_SAFETY] else 0.0
            if rs < inner:
                f = g[2 * block - 1]
        s = f * (1.0 / rs)
        fx = fx - s * x
        fy = fy - s * y
    x = vg[2]
    y = vg[3]
    r = math.sqrt(x * x + y * y)
    ok = r > 0.0
    rs = r if ok else 1.0
    f = 0.0
    if ok:
        model = ints[I_GOAL]
        if model == 1:
            f = -g[3 * block - 1]
        elif model == 2:
            f = pair_builtin(law, g, 2 * block, rs, desired0)
        else:
            f = pair_builtin(law, g, 2 * block, min(rs, 1.5 * desired0), desired0)
    s = f * (1.0 / rs)
    fx = fx - s * x
    fy = fy - s * y
    fr = g[3 * block]
    vx = (1.0 - fr) * vg[0]
    vy = (1.0 - fr) * vg[1]
    dt, mass, vmax = reals[R_DT], reals[R_MASS], reals[R_VMAX]
    vx = vx + dt * fx / mass
    vy = vy + dt * fy / mass
    speed = math.sqrt(vx * vx + vy * vy)
    if speed > vmax:
        vx = vx * vmax / speed
        vy = vy * vmax / speed
    if not active:
        return 0.0, 0.0
    return vx, vy


def _uint(rec, at, n):
    """The little-endian unsigned integer of ``n`` bytes at ``rec[at]``."""
    v = 0
    for i in range(n - 1, -1, -1):
        v = v * 256 + rec[at + i]
    return v


def _field_finite(f, a, b):
    """The finiteness rule of a float field: its left-to-right sum is finite."""
    s = 0.0
    for i in range(a, b):
        s = s + f[i]
    return b <= a or math.isfinite(s)


def answer_record(ints, reals, g, f, fb, ids, spins, out, rec):
    """Answer perception record ``rec`` (bytes) of this robot: the tick, with the tick
    and the command written into its action record ``out`` (uint8) and the command into
    ``f[0:2]``; or -1: not answered here (a record the Python path must read: malformed,
    another dimension, robot or run, paused, an inbox, larger than the scratch arrays,
    or a command that is not finite).

    ``ints``: :func:`plane_command`'s, then ``I_SPIN``, ``I_ID``, the limits ``L_*`` and
    the run's bytes from ``I_RUN``; ``reals`` and ``g``: :func:`plane_command`'s.
    Scratch: ``f`` float64 and ``fb`` the same memory as uint8, ``ids`` and ``spins``
    int64. Every rule of
    ``agents.protocol.tick.read_perception`` that could refuse a record is checked here
    too, so a record answered here is one the Python path accepts
    (tests/test_tick_compiled.py)."""
    limits = ints
    size = len(rec)
    if size < HEAD or size > limits[L_MESSAGE]:
        return -1
    if rec[0] != 68 or rec[1] != 80 or rec[2] != 1 or rec[3] != 2:  # "DP", v1, D = 2
        return -1
    flags = rec[4]
    if flags > 15 or rec[5] != 0:  # paused: the Python path stops the body
        return -1
    if rec[23] >= 128:  # a negative tick (read unsigned below, it would not fit)
        return -1
    stage = _uint(rec, 6, 2)
    rlen = _uint(rec, 8, 2)
    k = _uint(rec, 10, 2)
    m = _uint(rec, 12, 4)
    tick = _uint(rec, 16, 8)
    rid_ident = _uint(rec, 24, 4)
    n = _uint(rec, 28, 4)
    ilen = _uint(rec, 32, 4)
    if stage > 1000 or ilen != 0 or tick > limits[L_TICK] or n < 1 or n > limits[L_ID]:
        return -1
    if rid_ident != ints[I_ID] or k > limits[L_NEIGHBOURS] or m > limits[L_OBSTACLES]:
        return -1
    if rlen != ints.shape[0] - I_RUN or rlen > limits[L_RUN]:
        return -1
    nf = 2 * (2 + k + m) + m
    o = HEAD + rlen
    if nf > f.shape[0] or k > ids.shape[0] or o + 8 * nf + 5 * k != size:
        return -1
    for i in range(rlen):
        if rec[HEAD + i] != ints[I_RUN + i]:
            return -1
    for i in range(8 * nf):
        fb[i] = rec[o + i]
    rr = 4 + 2 * k
    ro = rr + 2 * m
    if not (_field_finite(f, 0, 2) and _field_finite(f, 2, 4) and _field_finite(f, 4, rr)
            and _field_finite(f, rr, ro) and _field_finite(f, ro, nf)):
        return -1
    o_rid = o + 8 * nf
    for j in range(k):
        v = _uint(rec, o_rid + 4 * j, 4)
        ids[j] = v - 4294967296 if v >= 2147483648 else v
        if ids[j] < 0 or ids[j] >= n or (j > 0 and ids[j] <= ids[j - 1]):
            return -1
        s = rec[o_rid + 4 * k + j]
        spins[j] = s - 256 if s >= 128 else s
    for j in range(m):
        if not f[ro + j] > 0.0:
            return -1
    vx, vy = plane_command(ints, reals, g, ints[I_SPIN], (f[0], f[1], f[2], f[3]), f, 4, ids,
                           spins, k, f, rr, f, ro, m, (flags & FLAG_ACTIVE) != 0)
    if not (math.isfinite(vx) and math.isfinite(vy)):
        return -1  # the body refuses it: the Python path does what it does
    for i in range(8):
        out[limits[L_TICK_AT] + i] = (tick >> (8 * i)) & 255
    f[0] = vx
    f[1] = vy
    at = limits[L_CMD_AT]
    for i in range(16):
        out[at + i] = fb[i]
    return tick
