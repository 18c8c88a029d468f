#!/usr/bin/env python3
"""Numba peer for the two-mass vibro-impact robot (Korendiy 2018): the same algorithm as
vibrobot's closed-form path, written the way a performance-minded researcher would write it in
Python with numba ``@njit``.

Model (as ``scipy_two_mass.py``), state ``(u, w, x2, v2)`` with ``u = x1 - x2``:

    Fs = c*u + mu*w + [engaged]*(c1*(u - gap) + mu1*w)      engaged while u >= gap
    Fe = F*sin(omega*t + xi)
    m*x1'' =  Fe - Fs + T12,   M*x2'' = -Fe + Fs - T12 + T2
    T12 in -b12*Sign(w),  b12 = f2*m*g;   T2 in -b2*Sign(v2),  b2 = f1*(M + m)*g

A mode is (ground, body, engaged), ground and body in {0 stick, +1 slip+, -1 slip-}.

Each mode is solved in closed form: while the body slides, ``u`` solves the forced linear
oscillator ``u'' + 2*zeta*u' + Omega^2*u = A*sin(omega*t + xi) + B`` (mass m while the platform
sticks, the reduced mass mM/(m + M) while it slides); while it sticks ``u`` is frozen. The
platform's velocity is affine in t and u' while it slides (momentum), zero while it sticks.

Every guard is then a sum of a few tones and a line, with its derivatives and bounds
``K >= |g''|``, ``K3 >= |g'''|`` over the rest of the segment (from the oscillator's moduli), and
``K7 >= |g^(7)|``, ``K8 >= |g^(8)|``. Events are located with certified root isolation: safe
steps from the lower parabola ``g + g'*d - K*d^2/2`` (a step that never skips a root, not even a
graze), certain crossings from the upper parabola, Householder (third order) aims inside a
bracket, speculative steps proved clear by the two-point Hermite/Bernstein certificate, and
bracketed Taylor-Newton polishing with certified stops. Transitions decide the contacts at
rest together by the 2x2 Coulomb problem (stick/slip enumeration), as the SciPy peer does.

``python3 bench/peers/numba_two_mass.py --set omega=50 --runs 2000`` prints one JSON line;
``--map`` times the 100 x 100 speed map (omega in [10, 60] rad/s, F in [50, 300] N, t_end = 5 s)
on ``--threads`` threads (default: NUMBA_NUM_THREADS, else 2).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time

import numpy as np
import numba
from numba import njit, prange

# ----------------------------------------------------------------------------- compile flags
# fastmath: 'contract' only (multiply-adds fused into FMA instructions: ~6 % faster, results
# within round-off of the strict ones). No 'nnan' or 'ninf': the root isolation relies on
# inf/NaN (a guard reported as never crossing is +inf; a degenerate step is NaN, which no
# comparison takes). No 'reassoc': the sincos kernel relies on exact rounding (Cody-Waite
# reduction with a Fast2Sum tail, the SHIFTER rounding trick). 'arcp' measured no faster.
# NUMBA_PEER_STRICT=1 compiles with strict IEEE arithmetic (no flags at all): the same
# operations as vibrobot's, in the same order, hence mostly the same bits.
STRICT = os.environ.get("NUMBA_PEER_STRICT", "") not in ("", "0")
FAST: set[str] = set() if STRICT else {"contract"}
# The strict variant is not cached (numba's cache does not tell the two flag sets apart).
JIT = dict(cache=not STRICT, error_model="numpy", fastmath=FAST, nogil=True)
# Small functions that take arrays are inlined by numba itself (at its IR level): a call that
# passes an array costs reference-count updates, and LLVM cannot remove those.
JIT_INLINE = dict(JIT, inline="always")

# ----------------------------------------------------------------------------- parameters
KEYS = ("m", "M", "c", "c1", "mu", "mu1", "delta", "ratio", "F", "omega", "xi", "f1", "f2", "g",
        "x1_0", "v1_0", "x2_0", "v2_0", "t_end")
DEFAULTS = (0.25, 5.5, 100.0, 3000.0, 0.0, 0.0, 0.04, 0.85, 100.0, 30.0, 0.0, 0.17, 0.17, 9.81,
            0.0, 0.0, 0.0, 0.0, 5.0)
(P_M, P_BM, P_C, P_C1, P_MU, P_MU1, P_DELTA, P_RATIO, P_F, P_OMEGA, P_XI, P_F1, P_F2, P_G,
 P_X10, P_V10, P_X20, P_V20, P_TEND) = range(19)

# Root isolation constants (the same as vibrobot's certified search).
NEWTON_OVERSHOOT = 1e-3
SHORT_OF_ROOT = 0.95
REACH = 2.5
SPECULATE_BEYOND = 1.2
ULPS = 4.0
PROBE = 1e-6
EPS = 2.220446049250313e-16
MIN_POS = 2.2250738585072014e-308
INF = math.inf
REM6 = (1.0 / 14400.0) * (1.0 + EPS)
REM8 = (1.0 / 2822400.0) * (1.0 + EPS)
COULOMB_TOL = 1e-12
BREAK_TOL = 1e-9
MAX_EVENTS = 1_000_000

# Guard ids (as the SciPy peer and vibrobot).
G_GROUND_SLIP, G_GROUND_LO, G_GROUND_HI = 0, 1, 2
G_BODY_SLIP, G_BODY_LO, G_BODY_HI = 3, 4, 5
G_SPRING = 6

# Guard buffer fields.
F_G, F_DG, F_DDG, F_K, F_K3, F_D3 = range(6)
LANES = 6

# Equation table fields (one row per (engaged, ground slides)).
(E_KIND, E_ZETA, E_W2, E_WD, E_R1, E_R2, E_ZRE, E_ZIM, E_INVW2, E_INVWD, E_LABS0, E_LABS1,
 E_ZABS, E_RATE) = range(14)
E_MT = 14  # the free mode's quarter turns (undamped)
E_SIZE = 20

# Segment array fields.
(S_T0, S_U0, S_W0, S_X20, S_V20, S_KIND, S_OM, S_WD, S_ZETA, S_R1, S_R2, S_E0RE, S_E0IM, S_UC,
 S_UNDAMPED, S_ACCEL, S_KAPPA, S_HOLD0, S_CLEAR0, S_CLEAR1, S_RATE, S_F, S_M, S_B12, S_B2,
 S_GAP) = range(26)
S_ZPR, S_ZPI, S_YPR, S_YPI, S_Y2P, S_BND, S_ZENV, S_YENV0, S_YENV1 = (26 + 6 * i for i in range(9))
S_MODS = 26 + 6 * 9  # moduli |Z|, |Y0|, |Y1| of the terms, and their rates
S_RATES = S_MODS + 3
# The last guard evaluation: time, u^(j) for j = 0..5, drive phase (sin, cos).
S_LT = S_RATES + 3
S_LD = S_LT + 1
S_LSIN = S_LD + 6
S_LCOS = S_LSIN + 1
# Quarter turns [1, -w, -w^2, w^3, w^4, -w^5] of the drive (w = omega) and of an undamped free
# mode (w = Omega): the j-th derivative of Re(P*e^{i w tau}) is DT[j] times the real (j even)
# or imaginary (j odd) part of the rotated P.
S_DT = S_LCOS + 1
S_MT = S_DT + 6
S_SIZE = S_MT + 6

# Model constants.
(M_GAP, M_B12, M_B2, M_INVM, M_INVBM, M_INVTOT, M_KAPPA, M_RED, M_HMAX0, M_HMAX1) = range(10)
M_SIZE = 10

# One float64 workspace per run holds everything (so that a call passes one array: every
# array argument of a call costs reference-count updates): the segment, two guard buffers
# (W[OB + (r + field)*LANES + lane], r in {0, 6}), the lanes' 7th/8th-derivative bounds, the
# pending flags and start values of degenerate lanes, the guard ids, the model constants and
# the four equations.
OB = S_SIZE
OH7 = OB + 12 * LANES
OH8 = OH7 + LANES
OPEND = OH8 + LANES
OGST = OPEND + LANES
OIDS = OGST + LANES
OMDL = OIDS + LANES
OEQ = OMDL + M_SIZE
W_SIZE = OEQ + 4 * E_SIZE

# ----------------------------------------------------------------------------- sincos
# fdlibm's sin/cos for |x| < 2^19*pi/2: Cody-Waite reduction by pi/2 in two parts, then the
# __kernel_sin / __kernel_cos minimax polynomials (the same kernel as vibrobot's trig.rs), the
# quadrant applied by selects rather than a jump; larger or non-finite arguments go to libm.
INV_PIO2 = 6.36619772367581382433e-01
PIO2_1 = 1.57079632673412561417e+00
PIO2_1T = 6.07710050650619224932e-11
S1, S2, S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
S4, S5, S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
C1, C2, C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
C4, C5, C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11
MEDIUM = 823549.6
SHIFTER = 6755399441055744.0


@njit(**JIT_INLINE)
def sincos_lane(x):
    """One lane of sincos2 (|x| < MEDIUM): the quadrant applied by selects, not a jump."""
    k = x * INV_PIO2 + SHIFTER
    f = k - SHIFTER
    r1 = x - f * PIO2_1
    w = f * PIO2_1T
    hi = r1 - w
    lo = (r1 - hi) - w
    z = hi * hi
    ww = z * z
    r = S2 + z * (S3 + z * S4) + z * ww * (S5 + z * S6)
    v = z * hi
    s = hi - ((z * (0.5 * lo - v * r) - lo) - v * S1)
    rc = z * (C1 + z * (C2 + z * C3)) + ww * ww * (C4 + z * (C5 + z * C6))
    hz = 0.5 * z
    om = 1.0 - hz
    c = om + (((1.0 - om) - hz) + (z * rc - hi * lo))
    q = f - 4.0 * math.floor(f * 0.25)
    odd = (q == 1.0) | (q == 3.0)
    ss = c if odd else s
    cc = s if odd else c
    ss = -ss if q >= 2.0 else ss
    cc = -cc if ((q == 1.0) | (q == 2.0)) else cc
    return ss, cc


@njit(**JIT_INLINE)
def sincos(x):
    """(sin x, cos x)."""
    if not (abs(x) < MEDIUM):
        return math.sin(x), math.cos(x)
    return sincos_lane(x)


@njit(**JIT_INLINE)
def sincos2(x, y):
    """(sin x, cos x, sin y, cos y): two sincos in straight-line code."""
    if not ((abs(x) < MEDIUM) & (abs(y) < MEDIUM)):
        return math.sin(x), math.cos(x), math.sin(y), math.cos(y)
    a, b = sincos_lane(x)
    c, d = sincos_lane(y)
    return a, b, c, d


# ----------------------------------------------------------------------------- small helpers
@njit(**JIT)
def lesser(a, b):
    return a if a < b else b


@njit(**JIT)
def greater(a, b):
    return a if a > b else b


@njit(**JIT)
def ulp(t):
    return EPS * greater(abs(t), MIN_POS)


@njit(**JIT)
def next_up(t):
    u = ulp(t)
    n = t + 0.5 * u
    return n if n > t else t + u


@njit(**JIT)
def safe_step(g, dg, k):
    root = math.sqrt(dg * dg + 2.0 * k * g)
    if dg > 0.0:
        return (dg + root) / k
    return 2.0 * g / (root - dg)


@njit(**JIT)
def certain_step(g, dg, k):
    if dg >= 0.0:
        return INF
    disc = dg * dg - 2.0 * k * g
    if disc < 0.0:
        return INF
    return 2.0 * g / (math.sqrt(disc) - dg)


@njit(**JIT)
def taylor_step(g, dg, ddg):
    disc = dg * dg - 2.0 * g * ddg
    if disc < 0.0:
        return -g / dg
    q = dg + math.copysign(math.sqrt(disc), dg)
    if q == 0.0:
        return -g / dg
    return -2.0 * g / q


@njit(**JIT)
def predicted_root(g, dg, ddg):
    disc = dg * dg - 2.0 * g * ddg
    if not (disc >= 0.0):
        return INF
    q = -0.5 * (dg + math.copysign(math.sqrt(disc), dg))
    r1 = 2.0 * q / ddg
    r2 = g / q
    p1 = r1 if r1 > 0.0 else INF
    p2 = r2 if r2 > 0.0 else INF
    return lesser(p1, p2)


@njit(**JIT)
def aim(est, dg, ddg, d3g):
    e2 = est * est
    slope = dg + ddg * est + 0.5 * d3g * e2
    refined = est - d3g * e2 * est / (6.0 * slope)
    return refined if math.isfinite(refined) else est


@njit(**JIT)
def householder(g, dg, ddg, d3g):
    dg2 = dg * dg
    num = g * (6.0 * dg2 - 3.0 * g * ddg)
    den = 6.0 * dg2 * dg - 6.0 * g * dg * ddg + g * g * d3g
    return -num / den


@njit(**JIT)
def bi(r, f, k):
    """Index of field f of lane k in guard buffer r (0 or 6). The mask (a no-op here) tells
    LLVM the index is not negative, which drops numba's wraparound of negative indices."""
    return (OB + (r + f) * LANES + k) & 0xFFFF


@njit(**JIT_INLINE)
def positive_over(W, r, k, d):
    g = W[bi(r, F_G, k)]
    dg = W[bi(r, F_DG, k)]
    if g + d * (dg - 0.5 * W[bi(r, F_K, k)] * d) > 0.0:
        return True
    return g + d * (dg + d * (0.5 * lesser(W[bi(r, F_DDG, k)], 0.0)
                              - W[bi(r, F_K3, k)] * d / 6.0)) > 0.0


@njit(**JIT)
def least_slope(dg, ddg, k, k3, d):
    first = -dg - k * d
    second = -greater(dg + d * (ddg + 0.5 * k3 * d), dg)
    return greater(first, second)


@njit(**JIT)
def third_order_error(est, third, slope):
    if slope > 0.0:
        return third * abs(est * est * est) / (6.0 * slope)
    return INF


@njit(**JIT)
def quintic_positive(a0, a1, a2, b0, b1, b2, h, k):
    d1 = h * (1.0 / 5.0)
    d2 = h * h * (1.0 / 20.0)
    c0 = a0
    c1 = a0 + d1 * a1
    c2 = a0 + 2.0 * d1 * a1 + d2 * a2
    c3 = b0 - 2.0 * d1 * b1 + d2 * b2
    c4 = b0 - d1 * b1
    c5 = b0
    h3 = h * h * h
    rem = 6.0 * (k * (h3 * h3) * REM6)
    # Raised to degree 6: 6*e_i = i*c_{i-1} + (6 - i)*c_i; the remainder in the middle one.
    ok = (c0 >= 0.0) and (c5 > 0.0)
    ok = ok and (1.0 * c0 + 5.0 * c1 > 0.0)
    ok = ok and (2.0 * c1 + 4.0 * c2 > 0.0)
    ok = ok and (3.0 * c2 + 3.0 * c3 > rem)
    ok = ok and (4.0 * c3 + 2.0 * c4 > 0.0)
    ok = ok and (5.0 * c4 + 1.0 * c5 > 0.0)
    return ok


@njit(**JIT)
def septic_positive(a0, a1, a2, a3, b0, b1, b2, b3, h, k):
    d1 = h * (1.0 / 7.0)
    d2 = h * h * (1.0 / 42.0)
    d3 = h * h * h * (1.0 / 210.0)
    c0 = a0
    c1 = a0 + d1 * a1
    c2 = a0 + 2.0 * d1 * a1 + d2 * a2
    c3 = a0 + 3.0 * d1 * a1 + 3.0 * d2 * a2 + d3 * a3
    c4 = b0 - 3.0 * d1 * b1 + 3.0 * d2 * b2 - d3 * b3
    c5 = b0 - 2.0 * d1 * b1 + d2 * b2
    c6 = b0 - d1 * b1
    c7 = b0
    h4 = (h * h) * (h * h)
    rem = 8.0 * (k * (h4 * h4) * REM8)
    ok = (c0 >= 0.0) and (c7 > 0.0)
    ok = ok and (1.0 * c0 + 7.0 * c1 > 0.0)
    ok = ok and (2.0 * c1 + 6.0 * c2 > 0.0)
    ok = ok and (3.0 * c2 + 5.0 * c3 > 0.0)
    ok = ok and (4.0 * c3 + 4.0 * c4 > rem)
    ok = ok and (5.0 * c4 + 3.0 * c5 > 0.0)
    ok = ok and (6.0 * c5 + 2.0 * c6 > 0.0)
    ok = ok and (7.0 * c6 + 1.0 * c7 > 0.0)
    return ok


# ----------------------------------------------------------------------------- the model
@njit(**JIT)
def equation(zeta, big_omega, a, omega, W, e):
    """The oscillator u'' + 2*zeta*u' + Omega^2*u = a*sin(omega*t + phi) + B into W[e:]
    (E_KIND = 0 where refused: no stiffness, near-critical damping, near resonance)."""
    w2 = big_omega * big_omega
    W[e + E_KIND] = 0.0
    if not (big_omega > 0.0) or not (zeta >= 0.0):
        return
    disc = zeta * zeta - w2
    if abs(disc) < 1e-6 * w2:
        return
    detune = w2 - omega * omega
    d = detune * detune + (2.0 * zeta * omega) * (2.0 * zeta * omega)
    if d * 1e3 * 1e3 < w2 * w2:
        return
    p = a * detune / d
    q = -a * 2.0 * zeta * omega / d
    W[e + E_ZETA] = zeta
    W[e + E_W2] = w2
    W[e + E_ZRE] = q
    W[e + E_ZIM] = -p
    W[e + E_INVW2] = 1.0 / w2
    W[e + E_ZABS] = math.sqrt(q * q + p * p)
    if disc < 0.0:
        wd = math.sqrt(-disc)
        W[e + E_KIND] = 1.0
        W[e + E_WD] = wd
        quarter_turns(wd, W, e + E_MT)
        W[e + E_INVWD] = 1.0 / wd
        W[e + E_LABS0] = big_omega
        W[e + E_LABS1] = 0.0
    else:
        s = math.sqrt(disc)
        r1 = -w2 / (zeta + s)
        r2 = -zeta - s
        W[e + E_KIND] = 2.0
        W[e + E_R1] = r1
        W[e + E_R2] = r2
        W[e + E_LABS0] = abs(r1)
        W[e + E_LABS1] = abs(r2)
    W[e + E_RATE] = greater(greater(omega, W[e + E_LABS0]), W[e + E_LABS1])


@njit(**JIT)
def quarter_turns(w, W, at):
    q = 1.0
    for j in range(6):
        W[at + j] = -q if (j % 4 == 1 or j % 4 == 2) else q
        q *= w


@njit(**JIT)
def build_model(p, W):
    quarter_turns(p[P_OMEGA], W, S_DT)
    m, bm = p[P_M], p[P_BM]
    inv_m, inv_bm = 1.0 / m, 1.0 / bm
    W[OMDL + M_GAP] = p[P_RATIO] * p[P_DELTA]
    W[OMDL + M_B12] = p[P_F2] * p[P_M] * p[P_G]
    W[OMDL + M_B2] = p[P_F1] * (bm + m) * p[P_G]
    W[OMDL + M_INVM] = inv_m
    W[OMDL + M_INVBM] = inv_bm
    W[OMDL + M_INVTOT] = 1.0 / (m + bm)
    W[OMDL + M_KAPPA] = m / (m + bm)
    red = m * bm / (m + bm)
    W[OMDL + M_RED] = red
    period = 2.0 * math.pi / p[P_OMEGA]
    for eng in range(2):
        k = p[P_C] + (p[P_C1] if eng else 0.0)
        wn = math.sqrt(k * (inv_m + inv_bm))
        natural = 2.0 * math.pi / wn if wn > 0.0 else INF
        # Largest step of vibrobot's numeric path; the probe over degenerate starts is 1e-6 of it.
        W[OMDL + M_HMAX0 + eng] = min(period, natural) / 8.0
        d = p[P_MU] + (p[P_MU1] if eng else 0.0)
        for gs in range(2):
            me = red if gs else m
            equation(d / (2.0 * me), math.sqrt(k / me), p[P_F] / me, p[P_OMEGA], W,
                     OEQ + (2 * eng + gs) * E_SIZE)


@njit(**JIT)
def solve_one(w, y_free, b):
    """One contact, y = w*r + y_free, r in -b*Sign(y): (state, r), the patterns in vibrobot's
    order (stick, slip+, slip-), the first consistent one."""
    scale = greater(greater(greater(0.0, abs(y_free)), b * w), MIN_POS)
    best_v = INF
    best_s = 0
    best_r = 0.0
    if w > 0.0:
        r = -y_free / w
        v = greater(0.0, (abs(r) - b) / greater(b, MIN_POS))
        if v <= COULOMB_TOL:
            return 0, r
        best_v, best_s, best_r = v, 0, r
    r = -b
    v = greater(0.0, -(y_free + w * r) / scale)
    if v <= COULOMB_TOL:
        return 1, r
    if v < best_v:
        best_v, best_s, best_r = v, 1, r
    r = b
    v = greater(0.0, (y_free + w * r) / scale)
    if v <= COULOMB_TOL:
        return -1, r
    if v < best_v:
        best_v, best_s, best_r = v, -1, r
    return best_s, best_r


@njit(**JIT)
def solve_two(w00, w01, w10, w11, y0, y1, b0, b1):
    """Two contacts (0 body, 1 ground): enumeration of the 9 stick/slip patterns in vibrobot's
    order (body fastest: stick, slip+, slip-), the first consistent one; (s0, s1, r0, r1)."""
    scale = greater(greater(0.0, abs(y0)), b0 * w00)
    scale = greater(greater(scale, abs(y1)), b1 * w11)
    scale = greater(scale, MIN_POS)
    best_v = INF
    bs0, bs1, br0, br1 = 0, 0, 0.0, 0.0
    for pat in range(9):
        c0 = pat % 3
        c1 = pat // 3
        s0 = 0 if c0 == 0 else (1 if c0 == 1 else -1)
        s1 = 0 if c1 == 0 else (1 if c1 == 1 else -1)
        r0 = -b0 * s0
        r1 = -b1 * s1
        if s0 == 0 and s1 == 0:
            det = w00 * w11 - w01 * w10
            if det <= 0.0:
                continue
            ri, rj = -y0, -y1
            r0 = (ri * w11 - w01 * rj) / det
            r1 = (w00 * rj - w10 * ri) / det
        elif s0 == 0:
            if w00 <= 0.0:
                continue
            r0 = -(y0 + w01 * r1) / w00
        elif s1 == 0:
            if w11 <= 0.0:
                continue
            r1 = -(y1 + w10 * r0) / w11
        v = 0.0
        if s0 == 0:
            v = greater(v, (abs(r0) - b0) / greater(b0, MIN_POS))
        else:
            v = greater(v, -((y0 + (w00 * r0 + w01 * r1)) * s0) / scale)
        if s1 == 0:
            v = greater(v, (abs(r1) - b1) / greater(b1, MIN_POS))
        else:
            v = greater(v, -((y1 + (w10 * r0 + w11 * r1)) * s1) / scale)
        if v <= COULOMB_TOL:
            return s0, s1, r0, r1
        if v < best_v:
            best_v, bs0, bs1, br0, br1 = v, s0, s1, r0, r1
    return bs0, bs1, br0, br1


@njit(**JIT)
def slip(v):
    return 1 if v > 0.0 else -1


@njit(**JIT)
def settle(fe, fs, w, v2, im, ibm, b0, b1, break_body, break_ground):
    """The contacts at rest (velocity exactly 0) decided together by the Coulomb problem
    y = W*r + y_free at the level of accelerations (0 body, 1 ground); a contact whose holding
    force has just reached its bound (`break_*`) slides against it, the other re-decided.
    Returns (ground, body)."""
    if w != 0.0 and v2 != 0.0:
        return slip(v2), slip(w)
    w00, w01, w10, w11 = im + ibm, -ibm, -ibm, ibm
    y0 = (fe - fs) * (im + ibm)
    y1 = -(fe - fs) * ibm
    free0 = w == 0.0
    free1 = v2 == 0.0
    s0 = slip(w)
    s1 = slip(v2)
    for _ in range(3):
        r0 = -b0 * s0 if s0 != 0 else 0.0
        r1 = -b1 * s1 if s1 != 0 else 0.0
        if free0 and free1:
            s0, s1, r0, r1 = solve_two(w00, w01, w10, w11, y0, y1, b0, b1)
        elif free0:
            s0, r0 = solve_one(w00, y0 + w01 * r1, b0)
        elif free1:
            s1, r1 = solve_one(w11, y1 + w10 * r0, b1)
        changed = False
        if free0 and break_body and s0 == 0 and abs(r0) >= b0 * (1.0 - BREAK_TOL):
            s0 = slip(-r0)
            free0 = False
            changed = True
        if free1 and break_ground and s1 == 0 and abs(r1) >= b1 * (1.0 - BREAK_TOL):
            s1 = slip(-r1)
            free1 = False
            changed = True
        if not changed:
            break
    return s1, s0


# ----------------------------------------------------------------------------- segments
@njit(**JIT_INLINE)
def start_segment(p, W, t0, s0, c0, u0, w0, x20, v20, ground, body, eng):
    """Closed-form segment of mode (ground, body, eng) from (t0, state) into W (drive phase
    (sin, cos) = (s0, c0) at t0); its guard ids into W[OIDS:]. Returns the number of lanes, or
    -1 where the mode has no closed form."""
    om = p[P_OMEGA]
    gs = 1 if ground != 0 else 0
    b2 = W[OMDL + M_B2]
    b12 = W[OMDL + M_B12]
    gap = W[OMDL + M_GAP]
    t2 = -b2 * ground
    t12 = -b12 * body
    W[S_T0] = t0
    W[S_U0] = u0
    W[S_W0] = w0
    W[S_X20] = x20
    W[S_V20] = v20
    W[S_OM] = om
    W[S_E0RE] = c0
    W[S_E0IM] = s0
    W[S_LT] = math.nan
    if body == 0:
        W[S_RATE] = 0.0
        W[S_KIND] = 0.0
        W[S_UC] = u0
        W[S_UNDAMPED] = 1.0
        for i in range(3):
            W[S_MODS + i] = 0.0
            W[S_RATES + i] = 0.0
    else:
        e = OEQ + (2 * eng + gs) * E_SIZE
        kind = W[e + E_KIND]
        if kind == 0.0:
            return -1
        me = W[OMDL + M_RED] if gs else p[P_M]
        preload = p[P_C1] * gap if eng else 0.0
        bb = (preload + t12) / me - (t2 * W[OMDL + M_INVBM] if gs else 0.0)
        ezr, ezi = W[e + E_ZRE], W[e + E_ZIM]
        zre = ezr * c0 - ezi * s0
        zim = ezr * s0 + ezi * c0
        uc = bb * W[e + E_INVW2]
        zeta = W[e + E_ZETA]
        y0 = u0 - zre - uc
        dy0 = w0 + om * zim
        W[S_KIND] = kind
        W[S_RATE] = W[e + E_RATE]
        W[S_UC] = uc
        W[S_ZETA] = zeta
        # Z*e^{i theta0}: the steady response in the rotation e^{i omega tau}.
        W[S_ZPR] = zre
        W[S_ZPI] = zim
        zabs = W[e + E_ZABS]
        W[S_MODS] = zabs
        W[S_RATES] = om
        if kind == 1.0:
            wd = W[e + E_WD]
            yre = y0
            yim = -(dy0 + zeta * y0) * W[e + E_INVWD]
            W[S_WD] = wd
            undamped = zeta == 0.0
            W[S_UNDAMPED] = 1.0 if undamped else 0.0
            lre, lim = -zeta, wd
            mod = math.sqrt(yre * yre + yim * yim)
            lab = W[e + E_LABS0]
            pr, pi = yre, yim
            zenv = zabs
            env = mod
            if undamped:
                # Y*(i Omega)^j from the quarter turns of the mode.
                W[S_YPR] = yre
                W[S_YPI] = yim
                for j in range(6):
                    W[S_MT + j] = W[e + E_MT + j]
                    W[S_BND + j] = zenv + env
                    env *= lab
                    zenv *= om
            else:
                for j in range(6):
                    W[S_YPR + j] = pr
                    W[S_YPI + j] = pi
                    W[S_ZENV + j] = zenv
                    W[S_YENV0 + j] = env
                    pr, pi = pr * lre - pi * lim, pr * lim + pi * lre
                    env *= lab
                    zenv *= om
            W[S_MODS + 1] = mod
            W[S_MODS + 2] = 0.0
            W[S_RATES + 1] = lab
            W[S_RATES + 2] = 0.0
        else:
            r1, r2 = W[e + E_R1], W[e + E_R2]
            ca = (dy0 - r2 * y0) / (r1 - r2)
            cb = y0 - ca
            W[S_R1] = r1
            W[S_R2] = r2
            W[S_UNDAMPED] = 0.0
            pa, pb = ca, cb
            zenv = zabs
            ea, eb = abs(ca), abs(cb)
            for j in range(6):
                W[S_YPR + j] = pa
                W[S_Y2P + j] = pb
                W[S_ZENV + j] = zenv
                W[S_YENV0 + j] = ea
                W[S_YENV1 + j] = eb
                pa *= r1
                pb *= r2
                ea *= abs(r1)
                eb *= abs(r2)
                zenv *= om
            W[S_MODS + 1] = abs(ca)
            W[S_MODS + 2] = abs(cb)
            W[S_RATES + 1] = abs(r1)
            W[S_RATES + 2] = abs(r2)
    kappa = W[OMDL + M_KAPPA] if gs else 0.0
    W[S_ACCEL] = t2 * W[OMDL + M_INVTOT] if gs else 0.0
    W[S_KAPPA] = kappa
    fs0 = p[P_C] * u0
    if eng:
        fs0 = fs0 + p[P_C1] * (u0 - gap)
    hold0 = fs0 + kappa * t2
    W[S_HOLD0] = hold0
    F = p[P_F]
    if body == 0:
        # A stuck body's guard b12 -/+ T12 = b12 -/+ (hold0 - F*sin) positive for all time is
        # reported as never crossing (as vibrobot does): least value b12 -/+ hold0 - |F|.
        margin = 64.0 * EPS * (abs(b12) + abs(hold0) + abs(F))
        W[S_CLEAR0] = 1.0 if b12 - hold0 - abs(F) > margin else 0.0
        W[S_CLEAR1] = 1.0 if b12 + hold0 - abs(F) > margin else 0.0
    W[S_F] = F
    W[S_M] = p[P_M]
    W[S_B12] = b12
    W[S_B2] = b2
    W[S_GAP] = gap
    n = 0
    if ground == 0:
        W[OIDS] = G_GROUND_LO
        W[OIDS + 1] = G_GROUND_HI
        n = 2
    else:
        W[OIDS] = G_GROUND_SLIP
        n = 1
    if body == 0:
        W[OIDS + n] = G_BODY_LO
        W[OIDS + n + 1] = G_BODY_HI
        n += 2
    else:
        W[OIDS + n] = G_BODY_SLIP
        n += 1
    W[OIDS + n] = G_SPRING
    return n + 1


@njit(**JIT_INLINE)
def end_state(W, t):
    """(u, u') at t: from the last guard evaluation by a Taylor polynomial of degree 4 where t
    is within 1e-4/rate of it (the remainder is far below round-off), as vibrobot does; else
    the closed form."""
    h = t - W[S_LT]
    if abs(h * W[S_RATE]) <= 1e-4:
        h2, h3, h4 = 0.5 * h, h * (1.0 / 3.0), 0.25 * h
        d = S_LD
        u = W[d] + h * (W[d + 1] + h2 * (W[d + 2] + h3 * (W[d + 3] + h4 * W[d + 4])))
        du = W[d + 1] + h * (W[d + 2] + h2 * (W[d + 3] + h3 * (W[d + 4] + h4 * W[d + 5])))
        return u, du
    return motion(W, t)


@njit(**JIT_INLINE)
def motion(W, t):
    """(u, u') at t."""
    tau = t - W[S_T0]
    kind = W[S_KIND]
    if kind == 0.0:
        return W[S_UC], 0.0
    sd, cd = sincos(W[S_OM] * tau)
    zr, zi = W[S_ZPR], W[S_ZPI]
    u = zr * cd - zi * sd + W[S_UC]
    du = W[S_DT + 1] * (zr * sd + zi * cd)
    if kind == 1.0:
        sm, cm = sincos(W[S_WD] * tau)
        yr, yi = W[S_YPR], W[S_YPI]
        if W[S_UNDAMPED] != 0.0:
            u += yr * cm - yi * sm
            du += W[S_MT + 1] * (yr * sm + yi * cm)
        else:
            dec = math.exp(-W[S_ZETA] * tau)
            sm *= dec
            cm *= dec
            u += yr * cm - yi * sm
            du += W[S_YPR + 1] * cm - W[S_YPI + 1] * sm
    else:
        ea = math.exp(W[S_R1] * tau)
        eb = math.exp(W[S_R2] * tau)
        u += W[S_YPR] * ea + W[S_Y2P] * eb
        du += W[S_YPR + 1] * ea + W[S_Y2P + 1] * eb
    return u, du


@njit(**JIT_INLINE)
def platform(W, ground, tau, u, w):
    if ground == 0:
        return W[S_V20], W[S_X20]
    a, k = W[S_ACCEL], W[S_KAPPA]
    v2 = W[S_V20] + a * tau - k * (w - W[S_W0])
    x2 = W[S_X20] + W[S_V20] * tau + 0.5 * a * tau * tau - k * (u - W[S_U0] - W[S_W0] * tau)
    return v2, x2


@njit(**JIT_INLINE)
def evaluate(W, ground, body, eng, t, r):
    """Every lane's guard at t into buffer r: value, first three derivatives, bounds K >= |g''|
    and K3 >= |g'''| over the rest of the segment."""
    tau = t - W[S_T0]
    kind = W[S_KIND]
    om = W[S_OM]
    if kind == 1.0:
        sd, cd, sm, cm = sincos2(om * tau, W[S_WD] * tau)
    else:
        sd, cd = sincos(om * tau)
        sm = cm = 0.0
    d0 = d1 = d2 = d3 = d4 = d5 = 0.0
    n2 = n3 = n4 = n5 = 0.0
    if kind == 0.0:
        d0 = W[S_UC]
    else:
        zr, zi = W[S_ZPR], W[S_ZPI]
        pre = zr * cd - zi * sd
        pim = zr * sd + zi * cd
        d0 = pre
        d1 = W[S_DT + 1] * pim
        d2 = W[S_DT + 2] * pre
        d3 = W[S_DT + 3] * pim
        d4 = W[S_DT + 4] * pre
        d5 = W[S_DT + 5] * pim
        if kind == 1.0 and W[S_UNDAMPED] != 0.0:
            n2, n3, n4, n5 = W[S_BND + 2], W[S_BND + 3], W[S_BND + 4], W[S_BND + 5]
            yr, yi = W[S_YPR], W[S_YPI]
            qre = yr * cm - yi * sm
            qim = yr * sm + yi * cm
            d0 += qre
            d1 += W[S_MT + 1] * qim
            d2 += W[S_MT + 2] * qre
            d3 += W[S_MT + 3] * qim
            d4 += W[S_MT + 4] * qre
            d5 += W[S_MT + 5] * qim
        elif kind == 1.0:
            dec = math.exp(-W[S_ZETA] * tau)
            sm *= dec
            cm *= dec
            n2 = W[S_ZENV + 2] + W[S_YENV0 + 2] * dec
            n3 = W[S_ZENV + 3] + W[S_YENV0 + 3] * dec
            n4 = W[S_ZENV + 4] + W[S_YENV0 + 4] * dec
            n5 = W[S_ZENV + 5] + W[S_YENV0 + 5] * dec
            d0 += W[S_YPR] * cm - W[S_YPI] * sm
            d1 += W[S_YPR + 1] * cm - W[S_YPI + 1] * sm
            d2 += W[S_YPR + 2] * cm - W[S_YPI + 2] * sm
            d3 += W[S_YPR + 3] * cm - W[S_YPI + 3] * sm
            d4 += W[S_YPR + 4] * cm - W[S_YPI + 4] * sm
            d5 += W[S_YPR + 5] * cm - W[S_YPI + 5] * sm
        else:
            ea = math.exp(W[S_R1] * tau)
            eb = math.exp(W[S_R2] * tau)
            d0 += W[S_YPR] * ea + W[S_Y2P] * eb
            d1 += W[S_YPR + 1] * ea + W[S_Y2P + 1] * eb
            d2 += W[S_YPR + 2] * ea + W[S_Y2P + 2] * eb
            d3 += W[S_YPR + 3] * ea + W[S_Y2P + 3] * eb
            d4 += W[S_YPR + 4] * ea + W[S_Y2P + 4] * eb
            d5 += W[S_YPR + 5] * ea + W[S_Y2P + 5] * eb
            n2 = W[S_ZENV + 2] + W[S_YENV0 + 2] * ea + W[S_YENV1 + 2] * eb
            n3 = W[S_ZENV + 3] + W[S_YENV0 + 3] * ea + W[S_YENV1 + 3] * eb
            n4 = W[S_ZENV + 4] + W[S_YENV0 + 4] * ea + W[S_YENV1 + 4] * eb
            n5 = W[S_ZENV + 5] + W[S_YENV0 + 5] * ea + W[S_YENV1 + 5] * eb
        d0 += W[S_UC]
    sin_t = W[S_E0IM] * cd + W[S_E0RE] * sd
    cos_t = W[S_E0RE] * cd - W[S_E0IM] * sd
    W[S_LT] = t
    W[S_LD] = d0
    W[S_LD + 1] = d1
    W[S_LD + 2] = d2
    W[S_LD + 3] = d3
    W[S_LD + 4] = d4
    W[S_LD + 5] = d5
    W[S_LSIN] = sin_t
    W[S_LCOS] = cos_t
    lane = 0
    if ground == 0:
        b2 = W[S_B2]
        if body == 0:
            ix = ((OB + r * LANES) & 0xFFFF) + 0
            W[ix] = b2
            W[ix + F_DG * LANES] = 0.0
            W[ix + F_DDG * LANES] = 0.0
            W[ix + F_K * LANES] = 0.0
            W[ix + F_K3 * LANES] = 0.0
            W[ix + F_D3 * LANES] = 0.0
            ix = ((OB + r * LANES) & 0xFFFF) + 1
            W[ix] = b2
            W[ix + F_DG * LANES] = 0.0
            W[ix + F_DDG * LANES] = 0.0
            W[ix + F_K * LANES] = 0.0
            W[ix + F_K3 * LANES] = 0.0
            W[ix + F_D3 * LANES] = 0.0
        else:
            # T2 = m*u'' while the platform sticks and the body slides.
            m = W[S_M]
            t2, dt2, ddt2 = m * d2, m * d3, m * d4
            c2, c3 = m * n4, m * n5
            ix = ((OB + r * LANES) & 0xFFFF) + 0
            W[ix] = b2 - t2
            W[ix + F_DG * LANES] = -dt2
            W[ix + F_DDG * LANES] = -ddt2
            W[ix + F_K * LANES] = c2
            W[ix + F_K3 * LANES] = c3
            W[ix + F_D3 * LANES] = -m * d5
            ix = ((OB + r * LANES) & 0xFFFF) + 1
            W[ix] = b2 + t2
            W[ix + F_DG * LANES] = dt2
            W[ix + F_DDG * LANES] = ddt2
            W[ix + F_K * LANES] = c2
            W[ix + F_K3 * LANES] = c3
            W[ix + F_D3 * LANES] = m * d5
        lane = 2
    else:
        # The sliding platform's velocity, v2 = v2_0 + a*tau - kappa*(u' - w0).
        sg = 1.0 if ground > 0 else -1.0
        kap = W[S_KAPPA]
        v2 = W[S_V20] + W[S_ACCEL] * tau - kap * (d1 - W[S_W0])
        ix = ((OB + r * LANES) & 0xFFFF) + 0
        W[ix] = sg * v2
        W[ix + F_DG * LANES] = sg * (W[S_ACCEL] - kap * d2)
        W[ix + F_DDG * LANES] = -sg * kap * d3
        W[ix + F_K * LANES] = kap * n3
        W[ix + F_K3 * LANES] = kap * n4
        W[ix + F_D3 * LANES] = -sg * kap * d4
        lane = 1
    if body == 0:
        # T12 = hold0 - F*sin(theta) while the body sticks.
        F = W[S_F]
        t12 = W[S_HOLD0] - F * sin_t
        dt12 = -F * om * cos_t
        ddt12 = F * om * om * sin_t
        c12 = F * om * om
        c3 = F * om * om * om
        d3t12 = F * om * om * om * cos_t
        b12 = W[S_B12]
        if W[S_CLEAR0] != 0.0:
            ix = ((OB + r * LANES) & 0xFFFF) + lane
            W[ix] = INF
            W[ix + F_DG * LANES] = 0.0
            W[ix + F_DDG * LANES] = 0.0
            W[ix + F_K * LANES] = 0.0
            W[ix + F_K3 * LANES] = 0.0
            W[ix + F_D3 * LANES] = 0.0
        else:
            ix = ((OB + r * LANES) & 0xFFFF) + lane
            W[ix] = b12 - t12
            W[ix + F_DG * LANES] = -dt12
            W[ix + F_DDG * LANES] = -ddt12
            W[ix + F_K * LANES] = c12
            W[ix + F_K3 * LANES] = c3
            W[ix + F_D3 * LANES] = -d3t12
        if W[S_CLEAR1] != 0.0:
            ix = ((OB + r * LANES) & 0xFFFF) + lane + 1
            W[ix] = INF
            W[ix + F_DG * LANES] = 0.0
            W[ix + F_DDG * LANES] = 0.0
            W[ix + F_K * LANES] = 0.0
            W[ix + F_K3 * LANES] = 0.0
            W[ix + F_D3 * LANES] = 0.0
        else:
            ix = ((OB + r * LANES) & 0xFFFF) + lane + 1
            W[ix] = b12 + t12
            W[ix + F_DG * LANES] = dt12
            W[ix + F_DDG * LANES] = ddt12
            W[ix + F_K * LANES] = c12
            W[ix + F_K3 * LANES] = c3
            W[ix + F_D3 * LANES] = d3t12
        lane += 2
    else:
        sb = 1.0 if body > 0 else -1.0
        ix = ((OB + r * LANES) & 0xFFFF) + lane
        W[ix] = sb * d1
        W[ix + F_DG * LANES] = sb * d2
        W[ix + F_DDG * LANES] = sb * d3
        W[ix + F_K * LANES] = n3
        W[ix + F_K3 * LANES] = n4
        W[ix + F_D3 * LANES] = sb * d4
        lane += 1
    if eng:
        ix = ((OB + r * LANES) & 0xFFFF) + lane
        W[ix] = d0 - W[S_GAP]
        W[ix + F_DG * LANES] = d1
        W[ix + F_DDG * LANES] = d2
        W[ix + F_K * LANES] = n2
        W[ix + F_K3 * LANES] = n3
        W[ix + F_D3 * LANES] = d3
    else:
        ix = ((OB + r * LANES) & 0xFFFF) + lane
        W[ix] = -(d0 - W[S_GAP])
        W[ix + F_DG * LANES] = -d1
        W[ix + F_DDG * LANES] = -d2
        W[ix + F_K * LANES] = n2
        W[ix + F_K3 * LANES] = n3
        W[ix + F_D3 * LANES] = -d3


@njit(**JIT_INLINE)
def high_bounds(W, ground, body, n):
    """Bounds on |g^(7)|, |g^(8)| per lane into W[OH7:], W[OH8:], from the bounds
    |u^(j)| <= sum of modulus*rate^j of the terms (no term grows)."""
    b7 = b8 = b9 = b10 = 0.0
    for i in range(3):
        a, q = W[S_MODS + i], W[S_RATES + i]
        q2 = q * q
        term = a * (q2 * q2) * (q2 * q)
        b7 += term
        term *= q
        b8 += term
        term *= q
        b9 += term
        term *= q
        b10 += term
    lane = 0
    if ground == 0:
        m = W[S_M]
        W[OH7] = m * b9
        W[OH8] = m * b10
        W[OH7 + 1] = m * b9
        W[OH8 + 1] = m * b10
        lane = 2
    else:
        k = W[S_KAPPA]
        W[OH7] = k * b8
        W[OH8] = k * b9
        lane = 1
    if body == 0:
        om = W[S_OM]
        om2 = om * om
        f7 = W[S_F] * (om2 * om2) * (om2 * om)
        W[OH7 + lane] = f7
        W[OH8 + lane] = f7 * om
        W[OH7 + lane + 1] = f7
        W[OH8 + lane + 1] = f7 * om
        lane += 2
    else:
        W[OH7 + lane] = b8
        W[OH8 + lane] = b9
        lane += 1
    for k in range(lane, n):
        W[OH7 + k] = b7
        W[OH8 + k] = b8


# ----------------------------------------------------------------------------- root isolation
@njit(**JIT)
def polish(W, ground, body, eng, k, a, ga, b, r, ev):
    """Root of lane k in [a, b], g(a) >= 0 > g(b), one root; buffer r holds the guards at b.
    Safeguarded Taylor-Newton, until the root is certified within a few ulps. Returns (a point
    past the root, at most a few ulps from it; evaluations)."""
    from_a = ga < -W[bi(r, F_G, k)]
    if from_a:
        evaluate(W, ground, body, eng, a, r)
        ev += 1
    x = a if from_a else b
    dx_old = b - a
    for _ in range(100):
        g, dg = W[bi(r, F_G, k)], W[bi(r, F_DG, k)]
        ddg, kk = W[bi(r, F_DDG, k)], W[bi(r, F_K, k)]
        tol = ULPS * ulp(x)
        est = taylor_step(g, dg, ddg)
        err = third_order_error(est, W[bi(r, F_K3, k)], abs(dg) - kk * (b - a))
        if g < 0.0:
            if abs(g / dg) <= tol:
                return x, ev
            if err <= tol and x + est > a:
                return min(next_up(x + est + err), x), ev
        else:
            hi = certain_step(g, dg, kk)
            if hi - safe_step(g, dg, kk) <= tol and x + hi < b:
                return min(next_up(x + hi), b), ev
            if err <= tol and x + est + err < b:
                return next_up(x + est + err), ev
        if b - a <= tol:
            return b, ev
        newton = x + aim(est, dg, ddg, W[bi(r, F_D3, k)])
        if newton > a and newton < b and abs(2.0 * g) <= abs(dx_old * dg):
            x_new = newton
        else:
            x_new = a + 0.5 * (b - a)
        if not (x_new > a and x_new < b):
            break
        dx_old = abs(x_new - x)
        x = x_new
        evaluate(W, ground, body, eng, x, r)
        ev += 1
        if W[bi(r, F_G, k)] < 0.0:
            b = x
        else:
            a = x
    return b, ev


@njit(**JIT_INLINE)
def certify(W, ra, rb, h, n):
    """What the guards at both ends of the step [t, t + h] (buffers ra, rb) prove: -2 nothing,
    -1 every lane positive over it, k >= 0 lane k crosses once (decreasing) and the others
    stay positive."""
    crossing = -1
    for k in range(n):
        if W[bi(rb, F_G, k)] < 0.0:
            ok = quintic_positive(-W[bi(ra, F_DG, k)], -W[bi(ra, F_DDG, k)], -W[bi(ra, F_D3, k)],
                                  -W[bi(rb, F_DG, k)], -W[bi(rb, F_DDG, k)], -W[bi(rb, F_D3, k)],
                                  h, W[OH7 + k])
            if not ok or crossing >= 0:
                return -2
            crossing = k
        elif not septic_positive(W[bi(ra, F_G, k)], W[bi(ra, F_DG, k)], W[bi(ra, F_DDG, k)],
                                 W[bi(ra, F_D3, k)], W[bi(rb, F_G, k)], W[bi(rb, F_DG, k)],
                                 W[bi(rb, F_DDG, k)], W[bi(rb, F_D3, k)], h, W[OH8 + k]):
            return -2
    return crossing


@njit(**JIT_INLINE)
def others_clear(W, r, n, cand, d):
    for j in range(n):
        if j != cand and not positive_over(W, r, j, d):
            return False
    return True


@njit(**JIT)
def find_crossing(W, ground, body, eng, n, t0, t_end, probe, may_end_at_start, ev):
    """The first guard crossing of the segment in (t0, t_end]: (t just past it, lane, evals),
    lane -1 where none.

    Start: a lane at zero without a positive rate, or whose guaranteed clearance is below the
    probe, is a degenerate start (a contact just broken away at its bound): it is left out of
    the march over the probe and decided at its end, as vibrobot does; a lane at zero whose rate
    stays negative over the probe is a crossing at the start itself.

    March: a Newton candidate (the lane whose linear extrapolation reaches zero first) with a
    certain crossing, monotone and the others clear, is aimed at by Householder's step inside
    its bracket (or its root returned once certified within a few ulps); far from a root a
    certified Newton step; otherwise a speculative step certified from its two ends, and
    failing that the safe step of the lower parabolas (which never skips a root)."""
    cur = 0
    evaluate(W, ground, body, eng, t0, 0)
    ev += 1
    any_pending = False
    for k in range(n):
        g, dg = W[bi(0, F_G, k)], W[bi(0, F_DG, k)]
        clearance = greater(g, 0.0) + probe * (dg - 0.5 * W[bi(0, F_K, k)] * probe)
        deg = ((g <= 0.0) and (dg <= 0.0)) or (clearance < 0.0)
        W[OPEND + k] = 1.0 if deg else 0.0
        any_pending = any_pending or deg
    t = t0
    if any_pending:
        if may_end_at_start:
            for k in range(n):
                if W[bi(0, F_G, k)] <= 0.0 and W[bi(0, F_DG, k)] + W[bi(0, F_K, k)] * probe < 0.0:
                    return t0, k, ev
        for k in range(n):
            W[OGST + k] = W[bi(0, F_G, k)]
        t_probe = t0 + probe
        while t < t_probe:
            nx = 6 - cur
            limit = INF
            for k in range(n):
                s = safe_step(W[bi(cur, F_G, k)], W[bi(cur, F_DG, k)], W[bi(cur, F_K, k)])
                if W[OPEND + k] == 0.0 and s < limit:
                    limit = s
            step = lesser(lesser(limit, t_probe - t), t_end - t)
            if step <= 0.0:
                return t_end, -1, ev
            evaluate(W, ground, body, eng, t + step, nx)
            ev += 1
            for k in range(n):
                if W[OPEND + k] == 0.0 and W[bi(nx, F_G, k)] < 0.0:
                    root, ev = polish(W, ground, body, eng, k, t, W[bi(cur, F_G, k)], t + step,
                                      nx, ev)
                    return root, k, ev
            t += step
            cur = nx
        for k in range(n):
            if W[OPEND + k] != 0.0 and W[bi(cur, F_G, k)] < 0.0:
                if W[OGST + k] > 0.0:
                    root, ev = polish(W, ground, body, eng, k, t0, W[OGST + k], t, cur, ev)
                    return root, k, ev
                return t, k, ev
    # The march; every lane positive at t (buffer cur).
    reach = math.nan
    have_high = False
    while True:
        nx = 6 - cur
        newton = INF
        cand = -1
        for k in range(n):
            dgk = W[bi(cur, F_DG, k)]
            if dgk < 0.0:
                d = W[bi(cur, F_G, k)] / -dgk
                if d < newton:
                    newton = d
                    cand = k
        if cand >= 0:
            gc, dgc = W[bi(cur, F_G, cand)], W[bi(cur, F_DG, cand)]
            ddgc, kc = W[bi(cur, F_DDG, cand)], W[bi(cur, F_K, cand)]
            hi = certain_step(gc, dgc, kc)
            lo = safe_step(gc, dgc, kc)
            k3 = W[bi(cur, F_K3, cand)]
            est = taylor_step(gc, dgc, ddgc)
            slope = least_slope(dgc, ddgc, kc, k3, hi)
            step = math.nan
            if t + hi <= t_end and slope > 0.0 and others_clear(W, cur, n, cand, hi):
                tol = ULPS * ulp(t)
                if hi - lo <= tol:
                    return next_up(t + hi), cand, ev
                err = third_order_error(est, k3, slope)
                if err <= tol and est >= lo and est <= hi:
                    return next_up(t + lesser(est + err, hi)), cand, ev
                aimed = householder(gc, dgc, ddgc, W[bi(cur, F_D3, cand)])
                if aimed >= lo and aimed <= hi:
                    step = aimed
                else:
                    step = lesser(greater(aimed, lo), hi)
            else:
                far = (est if est > 0.0 else newton) * (1.0 + NEWTON_OVERSHOOT)
                st = lesser(far, t_end - t)
                if least_slope(dgc, ddgc, kc, k3, st) > 0.0 and st > lo \
                        and others_clear(W, cur, n, cand, st):
                    step = st
            if step == step:
                evaluate(W, ground, body, eng, t + step, nx)
                ev += 1
                if W[bi(nx, F_G, cand)] < 0.0:
                    root, ev = polish(W, ground, body, eng, cand, t, gc, t + step, nx, ev)
                    return root, cand, ev
                t += step
                cur = nx
                continue
        # The safe step: the smallest of all lanes'.
        limit = INF
        limiting = -1
        for k in range(n):
            s = safe_step(W[bi(cur, F_G, k)], W[bi(cur, F_DG, k)], W[bi(cur, F_K, k)])
            if s < limit:
                limit = s
                limiting = k
        if t + limit >= t_end:
            return t_end, -1, ev
        if reach != reach:
            if not have_high:
                high_bounds(W, ground, body, n)
                have_high = True
            rr = INF
            for k in range(n):
                rr = lesser(rr, W[OH7 + k] / W[OH8 + k])
            reach = REACH * rr
        target = lesser(reach, t_end - t)
        for k in range(n):
            target = lesser(target, SHORT_OF_ROOT * predicted_root(
                W[bi(cur, F_G, k)], W[bi(cur, F_DG, k)], W[bi(cur, F_DDG, k)]))
        if target > SPECULATE_BEYOND * limit:
            evaluate(W, ground, body, eng, t + target, nx)
            ev += 1
            c = certify(W, cur, nx, target, n)
            if c == -1:
                if t + target >= t_end:
                    return t_end, -1, ev
                t += target
                cur = nx
                continue
            if c >= 0:
                root, ev = polish(W, ground, body, eng, c, t, W[bi(cur, F_G, c)], t + target,
                                  nx, ev)
                return root, c, ev
            reach = 0.25 * target
        if limit <= ulp(t):
            return t + ulp(t), limiting, ev
        evaluate(W, ground, body, eng, t + limit, nx)
        ev += 1
        for k in range(n):
            if W[bi(nx, F_G, k)] < 0.0:
                root, ev = polish(W, ground, body, eng, k, t, W[bi(cur, F_G, k)], t + limit,
                                  nx, ev)
                return root, k, ev
        t += limit
        cur = nx


# ----------------------------------------------------------------------------- the run
@njit(**JIT)
def run(p):
    """One run from the parameter vector `p` (KEYS order). Returns (x2_end, u_end, w_end,
    v2_end, segments, events, engagements, guard evaluations, status); status 0 ok, 1 a mode
    without closed form (near resonance or critical damping), 2 too many events."""
    W = np.zeros(W_SIZE)
    build_model(p, W)
    F, om, xi = p[P_F], p[P_OMEGA], p[P_XI]
    c, mu, c1, mu1 = p[P_C], p[P_MU], p[P_C1], p[P_MU1]
    gap = W[OMDL + M_GAP]
    im, ibm = W[OMDL + M_INVM], W[OMDL + M_INVBM]
    b12, b2 = W[OMDL + M_B12], W[OMDL + M_B2]
    t_end = p[P_TEND]
    t = 0.0
    u = p[P_X10] - p[P_X20]
    w = p[P_V10] - p[P_V20]
    x2 = p[P_X20]
    v2 = p[P_V20]
    eng = 1 if u >= gap else 0
    s0, c0 = sincos(om * t + xi)
    fs = c * u + mu * w + ((c1 * (u - gap) + mu1 * w) if eng else 0.0)
    ground, body = settle(F * s0, fs, w, v2, im, ibm, b12, b2, False, False)
    segments, events, engagements, ev = 1, 0, 0, 0
    ended_at_start = math.nan
    status = 0
    while t < t_end:
        n = start_segment(p, W, t, s0, c0, u, w, x2, v2, ground, body, eng)
        if n < 0:
            status = 1
            break
        probe = PROBE * W[OMDL + M_HMAX0 + eng]
        tc, lane, ev = find_crossing(W, ground, body, eng, n, t, t_end, probe,
                                     ended_at_start != t, ev)
        ended_at_start = tc if (lane >= 0 and tc == t) else math.nan
        t_cut = tc if lane >= 0 else t_end
        if body == 0:
            u_new, w_new = W[S_U0], 0.0
        else:
            u_new, w_new = end_state(W, t_cut)
        v2, x2 = platform(W, ground, t_cut - W[S_T0], u_new, w_new)
        # The drive's phase at the cut, rotated from the last evaluation where it turned by at
        # most 1e-4 rad (truncation below 1e-22), brought back to the unit circle; else anew.
        a = om * (t_cut - W[S_LT])
        if abs(a) <= 1e-4:
            a2 = a * a
            sa = a - a * a2 * (1.0 / 6.0)
            ca = 1.0 - a2 * (0.5 - a2 * (1.0 / 24.0))
            ls, lc = W[S_LSIN], W[S_LCOS]
            s0 = ls * ca + lc * sa
            c0 = lc * ca - ls * sa
            kn = 1.5 - 0.5 * (s0 * s0 + c0 * c0)
            s0 *= kn
            c0 *= kn
        else:
            s0, c0 = sincos(om * t_cut + xi)
        u, w = u_new, w_new
        t = t_cut
        if lane < 0:
            break
        guard = int(W[OIDS + lane])
        # The transition: a sliding velocity reaching zero is set to exactly 0; a holding force
        # at its bound marks the contact as breaking; the spring guard toggles the stop.
        brk_body = False
        brk_ground = False
        if guard == G_GROUND_SLIP:
            v2 = 0.0
        elif guard == G_GROUND_LO or guard == G_GROUND_HI:
            brk_ground = True
        elif guard == G_BODY_SLIP:
            w = 0.0
        elif guard == G_BODY_LO or guard == G_BODY_HI:
            brk_body = True
        else:
            if eng == 0:
                engagements += 1
            eng = 1 - eng
        if body == 0:
            w = 0.0
        if ground == 0:
            v2 = 0.0
        fs = c * u + mu * w + ((c1 * (u - gap) + mu1 * w) if eng else 0.0)
        ground, body = settle(F * s0, fs, w, v2, im, ibm, b12, b2, brk_body, brk_ground)
        events += 1
        segments += 1
        if events > MAX_EVENTS:
            status = 2
            break
    return x2, u, w, v2, segments, events, engagements, ev, status


@njit(parallel=True, **JIT)
def map_grid(base, omegas, forces, row_stride, out_x2, out_segments, out_evals, out_status):
    """Every (omega, F) point of the grid (omega slowest), one run each, in parallel over the
    omega rows, each row's points in order (neighbours run alike: caches and branch predictors
    stay warm; measured 4 % faster than a scattered order). numba splits a prange statically,
    so the rows are visited in a scrambled order (row = row_stride*c mod rows, row_stride
    coprime with the number of rows): each thread gets an even mix of cheap and costly rows."""
    no = omegas.shape[0]
    nf = forces.shape[0]
    for c in prange(no):
        row = (c * row_stride) % no
        for k in range(nf):
            j = row * nf + k
            p = base.copy()
            p[P_OMEGA] = omegas[row]
            p[P_F] = forces[k]
            r = run(p)
            out_x2[j] = r[0]
            out_segments[j] = r[4]
            out_evals[j] = r[7]
            out_status[j] = r[8]


# ----------------------------------------------------------------------------- Python side
def params(overrides: dict[str, float] | None = None) -> np.ndarray:
    """The parameter vector (KEYS order): the paper's defaults with `overrides`."""
    p = np.array(DEFAULTS, dtype=np.float64)
    for k, v in (overrides or {}).items():
        if k not in KEYS:
            raise KeyError(f"unknown parameter {k!r}; known: {', '.join(KEYS)}")
        p[KEYS.index(k)] = float(v)
    return p


def simulate(overrides: dict[str, float] | None = None) -> dict:
    """One run; x2_end, mean speed (x2_end - x2_0)/t_end as vibrobot's mean_speed, counts."""
    p = params(overrides)
    x2, u, w, v2, seg, events, eng, ev, status = run(p)
    if status:
        raise RuntimeError("a mode without closed form (near resonance or critical damping)"
                           if status == 1 else "too many events")
    return {"x2_end": float(x2), "mean_speed": float((x2 - p[P_X20]) / p[P_TEND]),
            "segments": int(seg), "events": int(events), "engagements": int(eng),
            "guard_evaluations": int(ev)}


@njit(**JIT)
def run_many(p, n):
    """n runs inside compiled code (the core time, without the call from Python)."""
    acc = 0.0
    for _ in range(n):
        acc += run(p)[0]
    return acc


def time_runs(overrides: dict[str, float] | None, runs: int) -> float:
    """Mean wall time per run of `runs` calls of the compiled run from Python, s."""
    p = params(overrides)
    t0 = time.perf_counter()
    for _ in range(runs):
        run(p)
    return (time.perf_counter() - t0) / runs


def time_runs_compiled(overrides: dict[str, float] | None, runs: int) -> float:
    """Mean wall time per run of `runs` runs looped inside compiled code, s."""
    p = params(overrides)
    run_many(p, 1)  # compiled on first use
    t0 = time.perf_counter()
    run_many(p, runs)
    return (time.perf_counter() - t0) / runs


def set_threads(n: int) -> None:
    numba.set_num_threads(n)


def axis(start: float, stop: float, count: int) -> np.ndarray:
    """vibrobot's evenly spaced axis (`evenly_spaced`, np.linspace's rule): start + i*step with
    step = (stop - start)/(count - 1), both ends exact; computed in plain Python floats."""
    step = (stop - start) / (count - 1) if count > 1 else 0.0
    vals = [start if i == 0 else (stop if i + 1 == count else start + i * step)
            for i in range(count)]
    return np.array(vals, dtype=np.float64)


def map(omegas, forces, t_end: float = 5.0, overrides: dict[str, float] | None = None):
    """x2_end over the grid (omega slowest, F fastest, as vibrobot's Grid), segments and
    status per point (arrays of len(omegas)*len(forces)); the guard evaluations per point are
    in `map.evals` after the call."""
    base = params({**(overrides or {}), "t_end": t_end})
    n = len(omegas) * len(forces)
    x2 = np.empty(n)
    seg = np.empty(n, dtype=np.int64)
    ev = np.empty(n, dtype=np.int64)
    st = np.empty(n, dtype=np.int64)
    rows = len(omegas)
    stride = next((q for q in (37, 41, 43, 47, 53, 59, 61, 67, 71, 73)
                   if q < rows and math.gcd(q, rows) == 1), 1)
    map_grid(base, np.asarray(omegas, dtype=np.float64), np.asarray(forces, dtype=np.float64),
             stride, x2, seg, ev, st)
    map.evals = ev
    return x2, seg, st


def time_map(threads: int, repeat: int, overrides: dict[str, float] | None = None,
             n_omega: int = 100, n_force: int = 100):
    """The speed map on `threads` threads: one warm-up map (compiles or loads the cache,
    starts the threads), then `repeat` timed ones."""
    set_threads(threads)
    ov = dict(overrides or {})
    t_end = ov.pop("t_end", 5.0)
    om = axis(10.0, 60.0, n_omega)
    fo = axis(50.0, 300.0, n_force)
    t0 = time.perf_counter()
    res = map(om, fo, t_end, ov)
    warm = time.perf_counter() - t0
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = map(om, fo, t_end, ov)
        times.append(time.perf_counter() - t0)
    return res, times, warm, om, fo


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--runs", type=int, default=200, help="timed runs (after one warm-up)")
    ap.add_argument("--map", action="store_true", help="time the 100x100 speed map instead")
    ap.add_argument("--threads", type=int,
                    default=int(os.environ.get("NUMBA_NUM_THREADS", "2")))
    ap.add_argument("--repeat", type=int, default=5, help="timed maps (with --map)")
    ap.add_argument("--dump", help="with --map: write 'index omega F x2_end segments evals' "
                                   "per point")
    a = ap.parse_args()
    ov = {}
    for kv in a.set:
        k, v = kv.split("=", 1)
        ov[k] = float(v)
    if a.map:
        (x2, seg, st), times, warm, om, fo = time_map(a.threads, a.repeat, ov)
        if a.dump:
            with open(a.dump, "w") as f:
                nf = len(fo)
                for j in range(len(x2)):
                    f.write(f"{j} {float(om[j // nf])!r} {float(fo[j % nf])!r} "
                            f"{float(x2[j])!r} {int(seg[j])} {int(map.evals[j])}\n")
        print(json.dumps({"points": int(len(x2)), "threads": a.threads, "repeat": a.repeat,
                          "best_s": min(times), "median_s": statistics.median(times),
                          "seconds": times, "warmup_s": warm,
                          "failed_points": int((st != 0).sum()),
                          "segments_total": int(seg.sum()),
                          "threading_layer": numba.threading_layer()}))
        return
    t0 = time.perf_counter()
    r = simulate(ov)  # warm-up: compiles on first use (or loads the cache)
    r["warmup_s"] = time.perf_counter() - t0
    # As vibrobot's `timing` example: the mean per run over --runs runs, each a call of the
    # compiled run from Python; and the same runs looped inside compiled code.
    r["runs"] = a.runs
    r["seconds_per_run"] = time_runs(ov, a.runs)
    r["seconds_per_run_compiled_loop"] = time_runs_compiled(ov, a.runs)
    print(json.dumps(r))

if __name__ == "__main__":
    sys.dont_write_bytecode = True
    main()
