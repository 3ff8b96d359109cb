"""LIPM Kalman filter of the CoM (estimation/com_filter.py): exact on the LIPM of eq. (3), less
noise than the raw kinematic velocity and less lag than a 10 Hz low-pass of it, config checks."""
import math

import numpy as np
import pytest

from dcm_walking.estimation.com_filter import LipmComFilter, LipmComFilterConfig

DT = 0.01
OMEGA = math.sqrt(9.81 / 0.52)


def lipm_walk(T=6.0):
    """Exact discrete LIPM (eq. (3), ZMP held over each tick) walking forward at 0.3 m/s and
    swaying +-3 cm sideways, its ZMP from a DCM law (xi_dot = xi_dot_ref - omega (xi - xi_ref)):
    (x, xdot, r) per tick, planar."""
    n = int(round(T / DT))
    ch, sh = math.cosh(OMEGA * DT), math.sinh(OMEGA * DT)
    w = 2 * math.pi / 0.6
    x = np.array([0.0, 0.0])
    v = np.array([0.0, 0.0])
    X, V, R = [], [], []
    for k in range(n):
        t = k * DT
        xi_ref = np.array([0.3 * t, 0.03 * math.sin(w * t)])
        xi_dot_ref = np.array([0.3, 0.03 * w * math.cos(w * t)])
        xi = x + v / OMEGA
        r = xi - xi_dot_ref / OMEGA + (xi - xi_ref)
        X.append(x.copy()); V.append(v.copy()); R.append(r)
        x, v = r + ch * (x - r) + sh / OMEGA * v, OMEGA * sh * (x - r) + ch * v
    return np.array(X), np.array(V), np.array(R)


def cfg(**kw):
    d = dict(dt=DT, omega=OMEGA, acc_noise=1.0, pos_noise=0.002, vel_noise=0.05)
    d.update(kw)
    return LipmComFilterConfig(**d)


def run(f, X, V, R):
    out_x, out_v = [], []
    for x, v, r in zip(X, V, R):
        f.set_input(x, v, r)
        f.advance()
        a, b = f.output()
        out_x.append(a); out_v.append(b)
    return np.array(out_x), np.array(out_v)


def test_exact_on_the_lipm_without_noise():
    X, V, R = lipm_walk()
    fx, fv = run(LipmComFilter(cfg()), X, V, R)
    assert np.max(np.abs(fx - X)) < 1e-12 and np.max(np.abs(fv - V)) < 1e-10


def test_noisy_velocity_is_smoothed_without_the_lag_of_a_low_pass():
    X, V, R = lipm_walk(T=10.0)
    rng = np.random.default_rng(1)
    Xm = X + rng.normal(scale=0.002, size=X.shape)
    Vm = V + rng.normal(scale=0.1, size=V.shape)
    Rm = R + rng.normal(scale=0.005, size=R.shape)          # F/T ZMP noise
    fx, fv = run(LipmComFilter(cfg(vel_noise=0.1)), Xm, Vm, Rm)
    # a 10 Hz first-order low-pass of the raw velocity (the joint-velocity filter's cutoff)
    a = 1.0 - math.exp(-2 * math.pi * 10.0 * DT)
    lp = np.zeros_like(Vm)
    lp[0] = Vm[0]
    for k in range(1, len(Vm)):
        lp[k] = lp[k - 1] + a * (Vm[k] - lp[k - 1])
    s = slice(100, None)
    xi = X + V / OMEGA
    rms = lambda e: float(np.sqrt(np.mean(np.sum(e[s] ** 2, axis=1))))   # noqa: E731
    e_raw = rms(Xm + Vm / OMEGA - xi)
    e_lp = rms(Xm + lp / OMEGA - xi)
    e_kf = rms(fx + fv / OMEGA - xi)
    assert e_kf < 0.4 * e_raw, (e_kf, e_raw)
    assert e_kf < 0.7 * e_lp, (e_kf, e_lp)        # the low-pass lags the swaying CoM


def test_without_a_zmp_the_prediction_holds_the_velocity():
    f = LipmComFilter(cfg())
    f.set_input([0.0, 0.0], [0.2, 0.0], None)
    f.advance()
    f.set_input([0.002, 0.0], [0.2, 0.0], None)
    f.advance()
    x, v = f.output()
    assert v[0] == pytest.approx(0.2, abs=1e-3) and x[0] == pytest.approx(0.002, abs=2e-4)


def test_config_errors_name_the_field():
    with pytest.raises(ValueError, match='acc_noise'):
        cfg(acc_noise=0.0)
    with pytest.raises(ValueError, match='vel_noise'):
        cfg(vel_noise=float('nan'))
    with pytest.raises(RuntimeError, match='before set_input'):
        LipmComFilter(cfg()).advance()
