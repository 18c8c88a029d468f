#!/usr/bin/env python3
"""Peer solver for the two-mass vibro-impact robot (Korendiy 2018), written the way the model is
usually solved in Python today: SciPy ``solve_ivp`` per mode, terminal events with direction -1
for every guard of the mode, and a restart from the event state in the next mode.

It implements the same model as vibrobot (``crates/vibrobot-core/src/model/two_mass``), written
in plain Python from the model's description (equations, mode table, guards, transition rules):

    u = x1 - x2, w = x1' - x2', state y = [u, w, x2, v2]
    Fs = c*u + mu*w + [engaged]*(c1*(u - gap) + mu1*w)      engaged while u >= gap
    Fe = F*sin(omega*t + xi)
    m*x1'' =  Fe - Fs + T12,   M*x2'' = -Fe + Fs - T12 + T2
    T12 in -b12*Sign(w),  b12 = f2*m*g;   T2 in -b2*Sign(v2),  b2 = f1*(M + m)*g

A mode is (ground, body, engaged) with ground, body in {0 (stick), +1 (slip+), -1 (slip-)}.

Run as a script for a quick check: ``python3 bench/peers/scipy_two_mass.py --set F=300 ...``.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.integrate import solve_ivp

# Relative slack of the Coulomb inequalities (round-off of the 2x2 solve).
COULOMB_TOL = 1e-12
# A contact whose holding force reached its bound breaks if the re-solved force is this close.
BREAK_TOL = 1e-9

# Guard indices (fixed, as in the model description).
G_GROUND_SLIP, G_GROUND_LO, G_GROUND_HI = 0, 1, 2
G_BODY_SLIP, G_BODY_LO, G_BODY_HI = 3, 4, 5
G_SPRING = 6

STICK = 0
LABEL = {0: "stick", 1: "slip+", -1: "slip-"}


@dataclass
class Params:
    m: float = 0.25
    M: float = 5.5
    c: float = 100.0
    c1: float = 3000.0
    mu: float = 0.0
    mu1: float = 0.0
    delta: float = 0.04
    ratio: float = 0.85
    F: float = 100.0
    omega: float = 30.0
    xi: float = 0.0
    f1: float = 0.17
    f2: float = 0.17
    g: float = 9.81
    x1_0: float = 0.0
    v1_0: float = 0.0
    x2_0: float = 0.0
    v2_0: float = 0.0
    t_end: float = 5.0

    def with_overrides(self, overrides: dict[str, float]) -> "Params":
        unknown = set(overrides) - set(self.__dataclass_fields__)
        if unknown:
            raise KeyError(f"unknown parameter(s): {sorted(unknown)}")
        return replace(self, **overrides)


@dataclass
class Result:
    x2_end: float
    y_end: list[float]
    segments: int
    events: int
    engagements: int
    immediate_events: int
    rhs_evals: int
    mode_end: str
    guard_counts: dict[int, int] = field(default_factory=dict)


def slip(s: float) -> int:
    """Sliding direction +1 for s > 0, otherwise -1."""
    return 1 if s > 0.0 else -1


def mode_code(mode: tuple[int, int, bool]) -> str:
    g, b, e = mode
    return f"{LABEL[g]}/{LABEL[b]}/{'engaged' if e else 'open'}"


class TwoMassPeer:
    def __init__(self, p: Params):
        self.p = p
        self.gap = p.ratio * p.delta
        self.b12 = p.f2 * p.m * p.g
        self.b2 = p.f1 * (p.M + p.m) * p.g
        self.im = 1.0 / p.m
        self.iM = 1.0 / p.M
        self.W = ((self.im + self.iM, -self.iM), (-self.iM, self.iM))
        # Shortest time scale per spring state: the drive period and the free relative
        # oscillation (reduced mass); used only for the optional max_step.
        def shortest(k: float) -> float:
            wn = math.sqrt(k * (self.im + self.iM))
            natural = 2.0 * math.pi / wn if wn > 0 else math.inf
            return min(2.0 * math.pi / p.omega, natural)

        self.t_short = (shortest(p.c), shortest(p.c + p.c1))
        self._events: dict[tuple[int, int, bool], list] = {}
        self._rhs: dict[tuple[int, int, bool], object] = {}
        self.nfev = 0

    # ---------------------------------------------------------------- forces
    def drive(self, t: float) -> float:
        return self.p.F * math.sin(self.p.omega * t + self.p.xi)

    def spring(self, u: float, w: float, engaged: bool) -> float:
        p = self.p
        fs = p.c * u + p.mu * w
        if engaged:
            fs += p.c1 * (u - self.gap) + p.mu1 * w
        return fs

    def friction(self, fe: float, fs: float, mode) -> tuple[float, float]:
        """(T12, T2): sliding friction, or the holding forces of stuck contacts."""
        ground, body, _ = mode
        t12s = -self.b12 * body
        t2s = -self.b2 * ground
        if ground == STICK and body == STICK:
            return fs - fe, 0.0
        if ground == STICK:
            return t12s, fe - fs + t12s
        if body == STICK:
            return fs - fe + t2s * self.p.m / (self.p.m + self.p.M), t2s
        return t12s, t2s

    # ------------------------------------------------------------- equations
    def rhs_for(self, mode):
        """Right-hand side of one mode (cached closure, plain floats inside)."""
        f = self._rhs.get(mode)
        if f is not None:
            return f
        ground, body, engaged = mode
        p, im, iM, gap = self.p, self.im, self.iM, self.gap
        F, om, xi, c, mu = p.F, p.omega, p.xi, p.c, p.mu
        k_e, d_e = (c + p.c1, mu + p.mu1) if engaged else (c, mu)
        off = p.c1 * gap if engaged else 0.0
        t12s, t2s = -self.b12 * body, -self.b2 * ground
        mm = p.m + p.M
        sin = math.sin
        peer = self

        if ground == STICK and body == STICK:
            def f(t, y):
                peer.nfev += 1
                return [y[1], 0.0, y[3], 0.0]
        elif ground == STICK:
            def f(t, y):
                peer.nfev += 1
                u, w = y[0], y[1]
                fs = k_e * u + d_e * w - off
                fe = F * sin(om * t + xi)
                return [w, (fe - fs + t12s) * im, y[3], 0.0]
        elif body == STICK:
            a2 = t2s / mm
            def f(t, y):
                peer.nfev += 1
                return [y[1], 0.0, y[3], a2]
        else:
            def f(t, y):
                peer.nfev += 1
                u, w = y[0], y[1]
                fs = k_e * u + d_e * w - off
                fe = F * sin(om * t + xi)
                a1 = (fe - fs + t12s) * im
                a2 = (-fe + fs - t12s + t2s) * iM
                return [w, a1 - a2, y[3], a2]
        self._rhs[mode] = f
        return f

    def events_for(self, mode):
        """Terminal events (direction -1) for the mode's active guards, tagged by guard index."""
        ev = self._events.get(mode)
        if ev is not None:
            return ev
        ground, body, engaged = mode
        gap, b12, b2 = self.gap, self.b12, self.b2
        fr = self.friction
        sp = self.spring
        dr = self.drive
        guards = []
        if ground == STICK:
            def g_lo(t, y):
                _, t2 = fr(dr(t), sp(y[0], y[1], engaged), mode)
                return b2 - t2
            def g_hi(t, y):
                _, t2 = fr(dr(t), sp(y[0], y[1], engaged), mode)
                return b2 + t2
            guards += [(G_GROUND_LO, g_lo), (G_GROUND_HI, g_hi)]
        else:
            guards.append((G_GROUND_SLIP, lambda t, y, s=float(ground): s * y[3]))
        if body == STICK:
            def gb_lo(t, y):
                t12, _ = fr(dr(t), sp(y[0], y[1], engaged), mode)
                return b12 - t12
            def gb_hi(t, y):
                t12, _ = fr(dr(t), sp(y[0], y[1], engaged), mode)
                return b12 + t12
            guards += [(G_BODY_LO, gb_lo), (G_BODY_HI, gb_hi)]
        else:
            guards.append((G_BODY_SLIP, lambda t, y, s=float(body): s * y[1]))
        if engaged:
            guards.append((G_SPRING, lambda t, y: y[0] - gap))
        else:
            guards.append((G_SPRING, lambda t, y: gap - y[0]))
        for _, g in guards:
            g.terminal = True
            g.direction = -1
        self._events[mode] = guards
        return guards

    # ------------------------------------------------------------- Coulomb
    def coulomb(self, y_free, free, state):
        """Solve y = W r + y_free, r_i in -b_i Sign(y_i) for the contacts marked free (index 0
        body, 1 ground); the others slide as `state` says. Returns (state, r)."""
        W = self.W
        b = (self.b12, self.b2)
        idx = [k for k in (0, 1) if free[k]]
        r_fixed = [-b[k] * state[k] for k in (0, 1)]
        if not idx:
            return list(state), r_fixed
        scale = max(max(abs(y_free[k]), b[k] * W[k][k]) for k in (0, 1))
        best = None
        # Patterns with more stuck contacts first: stick is preferred at round-off ties.
        choices = [(STICK,), (1,), (-1,)] if len(idx) == 1 else [
            (0, 0), (1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, 1), (1, -1), (-1, -1)]
        for pat in choices:
            st = list(state)
            r = list(r_fixed)
            for k, s in zip(idx, pat):
                st[k] = s
                r[k] = -b[k] * s
            stuck = [k for k in (0, 1) if free[k] and st[k] == STICK]
            if len(stuck) == 1:
                i = stuck[0]
                o = 1 - i
                r[i] = -(y_free[i] + W[i][o] * r[o]) / W[i][i]
            elif len(stuck) == 2:
                det = W[0][0] * W[1][1] - W[0][1] * W[1][0]
                r[0] = (-y_free[0] * W[1][1] + W[0][1] * y_free[1]) / det
                r[1] = (-W[0][0] * y_free[1] + W[1][0] * y_free[0]) / det
            viol = 0.0
            for k in idx:
                if st[k] == STICK:
                    viol = max(viol, (abs(r[k]) - b[k]) / max(b[k], 1e-300))
                else:
                    yk = y_free[k] + W[k][0] * r[0] + W[k][1] * r[1]
                    viol = max(viol, -(yk * st[k]) / max(scale, 1e-300))
            if viol <= COULOMB_TOL:
                return st, r
            if best is None or viol < best[0]:
                best = (viol, st, r)
        return best[1], best[2]

    def settle(self, t, y, engaged, must_break=(False, False)):
        """Decide the contacts at rest (exactly zero relative velocity) together."""
        fe = self.drive(t)
        fs = self.spring(y[0], y[1], engaged)
        y_free = ((fe - fs) * (self.im + self.iM), -(fe - fs) * self.iM)
        b = (self.b12, self.b2)
        vel = (y[1], y[3])
        free = [vel[0] == 0.0, vel[1] == 0.0]
        state = [slip(vel[0]), slip(vel[1])]
        for _ in range(3):
            state, r = self.coulomb(y_free, free, state)
            changed = False
            for k in (0, 1):
                if free[k] and must_break[k] and state[k] == STICK and abs(r[k]) >= b[k] * (1 - BREAK_TOL):
                    state[k] = slip(-r[k])  # slides against its friction force
                    free[k] = False
                    changed = True
            if not changed:
                break
        return (state[1], state[0], engaged)

    def transition(self, t, y, mode, guard):
        ground, body, engaged = mode
        must_break = [False, False]
        if guard == G_GROUND_SLIP:
            y[3] = 0.0
        elif guard in (G_GROUND_LO, G_GROUND_HI):
            must_break[1] = True
        elif guard == G_BODY_SLIP:
            y[1] = 0.0
        elif guard in (G_BODY_LO, G_BODY_HI):
            must_break[0] = True
        elif guard == G_SPRING:
            engaged = not engaged
        if body == STICK:
            y[1] = 0.0
        if ground == STICK:
            y[3] = 0.0
        return self.settle(t, y, engaged, tuple(must_break))

    @staticmethod
    def past_root(dense, g_fun, t_root):
        """First point t >= t_root with g(t) < 0 on the step's dense output (searched 1, 2,
        4, ... ulps ahead, at most 2**10 ulps), and the state there; the root itself if none."""
        ulp = math.ulp(t_root) if t_root != 0.0 else 5e-324
        t_try, dt = t_root, ulp
        for _ in range(12):
            y = dense(t_try)
            if g_fun(t_try, y) < 0.0:
                return t_try, [float(v) for v in y]
            t_try = t_root + dt
            dt *= 2.0
        y = dense(t_root)
        return t_root, [float(v) for v in y]

    @staticmethod
    def rk4(f, t, y, h):
        """One classical Runge-Kutta step (used only over the tiny restart nudge)."""
        k1 = f(t, y)
        k2 = f(t + 0.5 * h, [y[i] + 0.5 * h * k1[i] for i in range(4)])
        k3 = f(t + 0.5 * h, [y[i] + 0.5 * h * k2[i] for i in range(4)])
        k4 = f(t + h, [y[i] + h * k3[i] for i in range(4)])
        return [y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) for i in range(4)]

    # ------------------------------------------------------------- driver
    def simulate(self, rtol=1e-10, atol=None, method="DOP853", max_step=None, nudge=1e-12,
                 max_events=100_000) -> Result:
        """Integrate from the initial state to t_end.

        ``atol`` defaults to rtol times the state scales (delta for lengths, delta*omega for
        velocities). ``max_step`` None: solve_ivp's own step control; "auto": an eighth of the
        shortest period of the mode's spring state. ``nudge`` (s): every segment first advances
        this far in its new mode with one RK4 step and no event detection (see below).
        """
        p = self.p
        if atol is None:
            atol = rtol * np.array([p.delta, p.delta * p.omega, p.delta, p.delta * p.omega])
        self.nfev = 0
        t, t_end = 0.0, p.t_end
        y = [p.x1_0 - p.x2_0, p.v1_0 - p.v2_0, p.x2_0, p.v2_0]
        mode = self.settle(t, y, y[0] >= self.gap)
        segments, events, engagements, immediate = 1, 0, 0, 0
        guard_counts: dict[int, int] = {}

        def switch(t_ev, y, mode, guard):
            nonlocal events, segments, engagements
            if guard == G_SPRING and not mode[2]:
                engagements += 1
            guard_counts[guard] = guard_counts.get(guard, 0) + 1
            events += 1
            segments += 1
            if events > max_events:
                raise RuntimeError(f"more than {max_events} events (Zeno?) at t={t_ev}, "
                                   f"mode {mode_code(mode)}")
            return self.transition(t_ev, y, mode, guard)

        while t < t_end:
            f = self.rhs_for(mode)
            guards = self.events_for(mode)
            # Restart nudge. At a restart some guard of the new mode is exactly 0 (a velocity
            # set to 0, u at the gap). solve_ivp does not skip a root at t0: a crossing is
            # "g >= 0 at the step start, g <= 0 at its end", and brentq then returns t0 itself
            # since g(t0) = 0. That happens whenever the first step carries the guard up and
            # back below 0 (a short slide, e.g. the platform reversing for 2 ms inside a 7 ms
            # step): the real crossing later in the step is lost. Conversely a guard a few
            # ulps below 0 at the start is never seen at all. So: advance the nudge in the new
            # mode with one RK4 step and no events (guards are then strictly positive), and
            # check the guards there; one already negative is an event there and then.
            if nudge > 0.0:
                h = min(nudge, t_end - t)
                y = self.rk4(f, t, y, h)
                t = t + h
                if t >= t_end:
                    break
                neg = [k for k, (_, g) in enumerate(guards) if g(t, y) < 0.0]
                if neg:
                    immediate += 1
                    mode = switch(t, y, mode, guards[neg[0]][0])
                    continue
            hmax = self.t_short[int(mode[2])] / 8.0 if max_step == "auto" else (max_step or np.inf)
            sol = solve_ivp(f, (t, t_end), y, method=method, rtol=rtol, atol=atol,
                            events=[g for _, g in guards], max_step=hmax, dense_output=True)
            if sol.status < 0:
                raise RuntimeError(f"solve_ivp failed at t={t}: {sol.message}")
            if sol.status != 1:
                t = float(sol.t[-1])
                y = [float(v) for v in sol.y[:, -1]]
                break
            # The earliest terminal event ends the segment (ties: lowest guard index).
            fired = [(float(te[0]), k) for k, te in enumerate(sol.t_events) if len(te)]
            t_root, k = min(fired)
            guard, g_fun = guards[k]
            # brentq puts the root within a few ulps on either side of the crossing; the mode
            # switch is made at the first point past it (old guard < 0), where the forces that
            # decide the new mode are on the new side.
            t, y = self.past_root(sol.sol, g_fun, t_root)
            mode = switch(t, y, mode, guard)
        return Result(x2_end=y[2], y_end=y, segments=segments, events=events,
                      engagements=engagements, immediate_events=immediate,
                      rhs_evals=self.nfev, mode_end=mode_code(mode), guard_counts=guard_counts)


def simulate(overrides: dict[str, float] | None = None, **kw) -> Result:
    return TwoMassPeer(Params().with_overrides(overrides or {})).simulate(**kw)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--rtol", type=float, default=1e-10)
    ap.add_argument("--atol", type=float, default=None,
                    help="absolute tolerance (default rtol times the state scales)")
    ap.add_argument("--method", default="DOP853")
    ap.add_argument("--max-step", default=None, help='a number, or "auto"')
    ap.add_argument("--nudge", type=float, default=1e-12,
                    help="restart nudge in seconds (0: none)")
    ap.add_argument("--runs", type=int, default=1)
    a = ap.parse_args()
    ov = {}
    for kv in a.set:
        k, v = kv.split("=", 1)
        ov[k] = float(v)
    ms = a.max_step if a.max_step in (None, "auto") else float(a.max_step)
    best = math.inf
    for _ in range(a.runs):
        t0 = time.perf_counter()
        r = simulate(ov, rtol=a.rtol, atol=a.atol, method=a.method, max_step=ms, nudge=a.nudge)
        best = min(best, time.perf_counter() - t0)
    out = {"x2_end": r.x2_end, "segments": r.segments, "events": r.events,
           "engagements": r.engagements, "immediate_events": r.immediate_events,
           "rhs_evals": r.rhs_evals, "mode_end": r.mode_end,
           "guard_counts": {str(k): v for k, v in sorted(r.guard_counts.items())},
           "seconds_per_run": best}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
