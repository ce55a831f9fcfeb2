"""World.step's compiled ego integration (sim.world.ego_step_kernel) equals the plain
Python loop it replaced (DelayedActuator.at / effective and saferad.kinematics.advance),
bit for bit."""

from __future__ import annotations

import math

import numpy as np

from saferad.kinematics import advance
from sim.actuation import DelayedActuator
from sim.world import ego_step_kernel


def reference_step(x, y, yaw, v, kappa, v_lo, v_hi, t0, grid, odo, scan_t, act):
    """The loop of World.step before the kernel, on the actuator ``act`` itself."""
    rows, scan_states = [], []
    tp, j = t0, 0
    applied = act.effective(*act.at(t0), v)
    for tg, is_odo in zip(grid, odo, strict=True):
        while j < len(scan_t) and scan_t[j] <= tg + 1e-12:
            h = scan_t[j] - tp
            a_s = act.effective(*act.at(tp), v)
            bx = advance(x, y, yaw, v, a_s, kappa, h, v_lo, v_hi) if h > 0 else (x, y, yaw, v)
            scan_states.append((*bx, bx[3] * kappa))
            j += 1
        h = tg - tp
        if h > 0:
            applied = act.effective(*act.at(tp), v)
            x, y, yaw, v = advance(x, y, yaw, v, applied, kappa, h, v_lo, v_hi)
        if is_odo:
            rows.append((tg, x, y, yaw, v, v * kappa))
        tp = tg
    return (np.array(rows, dtype=float).T.copy(), np.array(scan_states).reshape(-1, 5),
            (x, y, yaw, v, applied))


def test_ego_step_kernel_is_the_python_loop() -> None:
    rng = np.random.default_rng(15)
    dt, n_sub = 0.0735, 7
    for trial in range(60):
        delay = float(rng.choice([0.0, 0.05, 0.2, 0.3]))
        ref_act, act = DelayedActuator(delay), DelayedActuator(delay)
        x, y, yaw = rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(-4, 4)
        v = float(rng.uniform(-2, 4))
        rx, ry, ryaw, rv = x, y, yaw, v
        allow_reverse = bool(trial % 2)
        v_lo, v_hi = (-2.0 if allow_reverse else 0.0), 3.0
        t0 = 0.0
        for _ in range(25):
            accel = float(rng.choice([-6.0, -1.0, 0.0, 0.8, 2.0]))
            kappa = math.tan(float(rng.uniform(-0.6, 0.6))) / 2.9
            t1 = t0 + dt
            d = math.copysign(1.0, v) if v != 0.0 else 0.0
            ref_act.push(t0, accel, d)
            act.push(t0, accel, d)
            sub = [t0 + dt * k / n_sub for k in range(1, n_sub + 1)]
            switch = act.switch_times(t0, t1)
            grid = sub + [float(w) for w in switch]
            odo = [True] * len(sub) + [False] * len(switch)
            go = sorted(range(len(grid)), key=grid.__getitem__)
            grid, odo = [grid[i] for i in go], [odo[i] for i in go]
            scan_t = sorted(float(t) for t in t0 + rng.uniform(0, dt, rng.integers(0, 6)))
            want = reference_step(rx, ry, ryaw, rv, kappa, v_lo, v_hi, t0, grid, odo, scan_t,
                                  ref_act)
            queue, a0, d0 = act.pending()
            odometry, scans, end = ego_step_kernel(x, y, yaw, v, kappa, v_lo, v_hi, t0,
                                                   np.array(grid), np.array(odo),
                                                   np.array(scan_t), queue, a0, d0)
            x, y, yaw, v, applied, a1, d1, n = end.tolist()
            act.taken(int(n), a1, d1)
            assert np.array_equal(odometry, want[0])
            assert np.array_equal(scans, want[1])
            assert (x, y, yaw, v, applied) == want[2]
            assert list(act._queue) == list(ref_act._queue) and act._active == ref_act._active
            rx, ry, ryaw, rv = want[2][:4]
            t0 = t1
