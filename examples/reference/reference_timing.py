"""What a user would otherwise write: the runs of `examples/reference_timing.rs` in
numpy (a fixed-step RK4 loop) and scipy (`solve_ivp`, RK45 = Dormand-Prince), printing
the same numbers so that results can be compared as well as times.

    python3 -m venv /tmp/py && /tmp/py/bin/pip install numpy scipy
    /tmp/py/bin/python examples/reference/reference_timing.py

The model definitions repeat `gear::dynamics::SdofBacklash` (paper 004, eq. 4d, with the
parameters of tests/data/sdof_backlash_sweep.json) and
`gear::dynamics::synthetic::face_gear_8dof(false)` term by term. The code is the plain
version a careful user writes: one right-hand-side function, numpy for the 8-DOF
matrix products, Python floats for the scalar oscillator (faster than numpy there).
"""

import math
import time

import numpy as np
from scipy.integrate import solve_ivp

TAU = 2.0 * math.pi


def best_of(reps, f):
    """Best wall time, best CPU time (time.process_time) and the last result of reps runs."""
    best, best_cpu, out = math.inf, math.inf, None
    for _ in range(reps):
        c = time.process_time()
        t = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t)
        best_cpu = min(best_cpu, time.process_time() - c)
    return best, best_cpu, out


# ---- 1. Single-DOF backlash oscillator (paper 004 eq. 4d), Omega = 0.9.
ZETA, LOAD, A1, OMEGA = 0.05, 0.1, 0.2, 0.9


def sdof_deflection(t, lam):
    return lam  # no transmission error


def sdof_rhs(t, lam, dlam):
    k = 1.0 + A1 * math.cos(OMEGA * t)
    if lam > 1.0:
        f = k * (lam - 1.0)
    elif lam < -1.0:
        f = k * (lam + 1.0)
    else:
        f = 0.0
    return LOAD - f - 2.0 * ZETA * dlam


def sdof_rk4(h, steps, period):
    lam, dlam, t = 1.0 + LOAD, 0.0, 0.0
    t_end = h * steps
    start = t_end - 0.1 * t_end - 1e-12 * t_end
    every = round(period / 100.0 / h)
    acc, cnt = 0.0, 0
    for i in range(steps):
        k1q, k1v = dlam, sdof_rhs(t, lam, dlam)
        k2q, k2v = dlam + 0.5 * h * k1v, sdof_rhs(t + 0.5 * h, lam + 0.5 * h * k1q, dlam + 0.5 * h * k1v)
        k3q, k3v = dlam + 0.5 * h * k2v, sdof_rhs(t + 0.5 * h, lam + 0.5 * h * k2q, dlam + 0.5 * h * k2v)
        k4q, k4v = dlam + h * k3v, sdof_rhs(t + h, lam + h * k3q, dlam + h * k3v)
        lam += h / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q)
        dlam += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
        t = (i + 1) * h
        if (i + 1) % every == 0 and t >= start:
            acc += lam * lam
            cnt += 1
    return math.sqrt(acc / cnt)


def sdof_rk45(span, period, rtol, atol):
    t_eval = np.arange(0.0, span * (1.0 + 1e-12), period / 100.0)
    t_eval = t_eval[t_eval <= span]
    sol = solve_ivp(
        lambda t, y: (y[1], sdof_rhs(t, y[0], y[1])),
        (0.0, span),
        [1.0 + LOAD, 0.0],
        method="RK45",
        rtol=rtol,
        atol=atol,
        t_eval=t_eval,
    )
    keep = sol.t >= span - 0.1 * span - 1e-12 * span
    return math.sqrt(np.mean(sol.y[0][keep] ** 2)), sol.nfev


# ---- 2. The 8-DOF helical face-gear pair (face_gear_8dof(false)).
an, beta = math.radians(20.0), math.radians(15.0)
a1, a2, a3, a4, a5, a6 = (
    math.sin(an) * math.sin(beta),
    math.sin(an) * math.cos(beta),
    math.cos(an) * math.sin(beta),
    math.cos(an) * math.cos(beta),
    math.sin(an),
    math.cos(an),
)
mp, mg, jp, jg, rp, rg = 2.0, 6.0, 2e-3, 5e-2, 0.04, 0.12
kb, cb = 1e8, 500.0
M = np.array([mp, mp, mp, jp, mg, mg, mg, jg])
KD = np.array([kb, kb, kb, 0.0, kb, kb, kb, 0.0])
CD = np.array([cb, cb, cb, 0.0, cb, cb, cb, 0.0])
H = np.array([a5, a3, a4, a4 * rp, -a5, -a3, -a4, -a4 * rg])
FDIR = np.array([a6, -a1, -a2, -a2 * rp, -a6, a1, a2, a2 * rg])
WM = TAU * 1000.0
KM, KA, HALF_B, E1, EPH, CM, MU, PITCH = 3e8, 0.2, 5e-5, 1e-5, 0.3, 1000.0, 0.05, 0.45
F_CONST = np.array([0.0, 0.0, 0.0, 100.0, 0.0, 0.0, 0.0, -300.0])
UNIT3 = np.eye(8)[3]


def mesh_deflection(t, q, v):
    th = WM * t
    e = E1 * math.cos(th + EPH)
    de = -E1 * math.sin(th + EPH) * WM
    return float(H @ q) - e, float(H @ v) - de, th


def face_gear_rhs(t, q, v):
    delta, rate, th = mesh_deflection(t, q, v)
    k = KM * (1.0 + KA * math.cos(th))
    if delta > HALF_B:
        fe = k * (delta - HALF_B)
    elif delta < -HALF_B:
        fe = k * (delta + HALF_B)
    else:
        fe = 0.0
    fm = fe + CM * rate
    s = th / TAU
    eta = -1.0 if s - math.floor(s) < PITCH else 1.0
    f = F_CONST + 10.0 * math.cos(WM / 23.0 * t - math.pi / 2) * UNIT3
    f = f - KD * q - CD * v - fm * H - eta * MU * fm * FDIR
    return f / M


def face_gear_rk4(h, steps, period):
    q, v, t = np.zeros(8), np.zeros(8), 0.0
    t_end = h * steps
    start = t_end - 0.1 * t_end - 1e-12 * t_end
    every = round(period / 100.0 / h)
    acc, cnt = 0.0, 0
    for i in range(steps):
        k1q, k1v = v, face_gear_rhs(t, q, v)
        k2q = v + 0.5 * h * k1v
        k2v = face_gear_rhs(t + 0.5 * h, q + 0.5 * h * k1q, k2q)
        k3q = v + 0.5 * h * k2v
        k3v = face_gear_rhs(t + 0.5 * h, q + 0.5 * h * k2q, k3q)
        k4q = v + h * k3v
        k4v = face_gear_rhs(t + h, q + h * k3q, k4q)
        q = q + h / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q)
        v = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
        t = (i + 1) * h
        if (i + 1) % every == 0 and t >= start:
            d = mesh_deflection(t, q, v)[0]
            acc += d * d
            cnt += 1
    return math.sqrt(acc / cnt), q[0]


def face_gear_rk45(span, period, rtol, atol):
    t_eval = np.arange(0.0, span * (1.0 + 1e-12), period / 100.0)
    t_eval = t_eval[t_eval <= span]
    sol = solve_ivp(
        lambda t, y: np.concatenate((y[8:], face_gear_rhs(t, y[:8], y[8:]))),
        (0.0, span),
        np.zeros(16),
        method="RK45",
        rtol=rtol,
        atol=atol,
        t_eval=t_eval,
    )
    keep = sol.t >= span - 0.1 * span - 1e-12 * span
    d = [mesh_deflection(t, y[:8], y[8:])[0] for t, y in zip(sol.t[keep], sol.y.T[keep])]
    return math.sqrt(np.mean(np.square(d))), sol.nfev


if __name__ == "__main__":
    period = TAU / OMEGA
    t, c, rms = best_of(3, lambda: sdof_rk4(period / 200.0, 20_000, period))
    print(f"sdof rk4    : 20000 steps in {t * 1e3:.3f} ms ({t / 20000 * 1e9:.1f} ns/step), CPU {c * 1e3:.3f} ms ({c / 20000 * 1e9:.1f} ns/step), rms lambda {rms:.9f}")
    t, c, (rms, nfev) = best_of(3, lambda: sdof_rk45(100.0 * period, period, 1e-8, 1e-10))
    print(f"sdof rk45   : {nfev} evaluations in {t * 1e3:.3f} ms, CPU {c * 1e3:.3f} ms, rms lambda {rms:.9f}")
    t, c, (rms, xp) = best_of(1, lambda: face_gear_rk4(1e-5, 100_000, 1e-3))
    print(f"8dof rk4    : 100000 steps in {t * 1e3:.3f} ms ({t / 100000 * 1e9:.1f} ns/step), CPU {c * 1e3:.3f} ms ({c / 100000 * 1e9:.1f} ns/step), rms dte {rms:.9e} m, x_p {xp:.9e} m")
    t, c, (rms, nfev) = best_of(1, lambda: face_gear_rk45(0.1, 1e-3, 1e-6, 1e-9))
    print(f"8dof rk45   : {nfev} evaluations in {t * 1e3:.3f} ms, CPU {c * 1e3:.3f} ms, rms dte {rms:.9e} m")
