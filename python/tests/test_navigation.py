"""The navigation filter from Python (`vrp_guidance.PositionFilter`, docs/sensors.md "Navigation filter")
against the filter's equations re-typed here in numpy (a scalar Kalman filter per axis: trapezoidal dead
reckoning, q = (σ_v² + |v|² σ_ψ²)·T_v, K = P/(P + σ_p²)), and against the fixed point of the scalar
discrete Riccati equation."""

import math

import numpy as np
import pytest

import vrp_guidance as vg


def reference_filter(times, velocities, fixes, fix_sigma, velocity_sigma, heading_sigma, period):
    """The textbook filter with on-time fixes: `fixes[k]` is None or the fix taken at `times[k]`."""
    r = fix_sigma**2
    p_hat, var, out = None, None, []
    v_prev = velocities[0]
    for k, t in enumerate(times):
        v = velocities[k]
        if p_hat is not None and k > 0:
            dt = t - times[k - 1]
            vbar = 0.5 * (v_prev + v)
            p_hat = p_hat + vbar * dt
            var = var + (velocity_sigma**2 + vbar @ vbar * heading_sigma**2) * period * dt
        v_prev = v
        if fixes[k] is not None:
            if p_hat is None:
                p_hat, var = np.array(fixes[k], float), r
            else:
                gain = var / (var + r)
                p_hat = p_hat + gain * (np.asarray(fixes[k]) - p_hat)
                var = (1.0 - gain) * var
        out.append(None if p_hat is None else (p_hat.copy(), var))
    return out


def test_the_filter_is_the_retyped_kalman_filter():
    rng = np.random.default_rng(4)
    times = 0.1 * np.arange(400)
    velocities = np.column_stack([0.6 * np.cos(0.05 * times), 0.4 * np.sin(0.03 * times)])
    velocities += 0.01 * rng.standard_normal(velocities.shape)
    fixes = [tuple(rng.normal(0.0, 0.7, 2) + [3.0, -2.0]) if k % 10 == 3 else None for k in range(len(times))]
    params = (0.7, 0.01, math.radians(0.2), 0.1)
    expect = reference_filter(times, velocities, fixes, *params)
    f = vg.PositionFilter(*params)
    assert f.estimate() is None and f.variance() is None
    compared = 0
    for k, t in enumerate(times):
        f.propagate(float(t), tuple(velocities[k]))
        if fixes[k] is not None:
            f.correct(float(t), fixes[k])
        got, want = f.estimate(), expect[k]
        assert (got is None) == (want is None), k
        if want is not None:
            assert np.allclose(got, want[0], rtol=0, atol=1e-12), (k, got, want[0])
            assert abs(f.variance() - want[1]) <= 1e-15 + 1e-12 * want[1], k
            compared += 1
    assert compared > 390


def test_the_variance_reaches_the_riccati_fixed_point():
    # Fixes every 1 s, no motion: P⁻ solves P² − Q P − Q R = 0 with Q = σ_v² T_v · 1 s, R = σ_p².
    fix_sigma, velocity_sigma, period = 0.7, 0.01, 0.1
    q, r = velocity_sigma**2 * period, fix_sigma**2
    p_minus = (q + math.sqrt(q * q + 4 * q * r)) / 2
    f = vg.PositionFilter(fix_sigma, velocity_sigma, 0.0, period)
    for k in range(30001):
        t = 0.1 * k
        f.propagate(t, (0.0, 0.0))
        if k % 10 == 0:
            before = f.variance()
            f.correct(t, (0.0, 0.0))
    assert before == pytest.approx(p_minus, rel=1e-9)
    assert f.variance() == pytest.approx(p_minus * r / (p_minus + r), rel=1e-9)


def test_from_scenario_uses_the_sensor_channels_and_bad_values_name_the_field():
    scn = vg.Scenario.preset("paper-varying-current-noisy")
    f = vg.PositionFilter.from_scenario(scn)
    f.propagate(0.0, (0.0, 0.0))
    f.correct(0.0, (1.0, 2.0))
    # The first fix is the estimate, with the position channel's variance σ_p² = 0.7².
    assert f.estimate() == (1.0, 2.0)
    assert f.variance() == pytest.approx(0.49, rel=1e-15)
    # A non-finite input is refused by name and leaves the estimate.
    with pytest.raises(ValueError, match="navigation.velocity_ned"):
        f.propagate(0.1, (float("nan"), 0.0))
    assert f.estimate() == (1.0, 2.0)
    with pytest.raises(ValueError, match="navigation.velocity_period"):
        vg.PositionFilter(0.7, 0.01, 0.0, 0.0)
    with pytest.raises(ValueError, match="navigation.fix_sigma"):
        vg.PositionFilter(float("nan"), 0.01, 0.0, 0.1)


def reference_heading_filter(times, rates, compass, heading_sigma, rate_sigma, period, bias_sigma):
    """The two-state (heading, gyro bias) filter of the module docs, re-typed with numpy matrices."""
    x, P, out, r_prev = None, None, [], rates[0]
    R = heading_sigma**2
    for k, t in enumerate(times):
        r = rates[k]
        if x is not None and k > 0:
            dt = t - times[k - 1]
            F = np.array([[1.0, -dt], [0.0, 1.0]])
            x = np.array([x[0] + (0.5 * (r_prev + r) - x[1]) * dt, x[1]])
            Q = np.diag([rate_sigma**2 * period * dt + ((r - r_prev) * dt) ** 2 / 12.0, 0.0])
            P = F @ P @ F.T + Q
        r_prev = r
        if x is None:
            x, P = np.array([compass[k], 0.0]), np.diag([R, bias_sigma**2])
        else:
            H = np.array([[1.0, 0.0]])
            S = (H @ P @ H.T)[0, 0] + R
            K = (P @ H.T)[:, 0] / S
            y = (compass[k] - x[0] + math.pi) % (2 * math.pi) - math.pi
            x = x + K * y
            P = (np.eye(2) - np.outer(K, H[0])) @ P
        out.append(((x[0] + math.pi) % (2 * math.pi) - math.pi, x[1], P[0, 0]))
    return out


def test_the_heading_filter_is_the_retyped_two_state_filter():
    rng = np.random.default_rng(7)
    times = 0.1 * np.arange(3000)
    truth = 3.0 + 0.5 * np.sin(0.05 * times) + 0.02 * times  # through ±π
    rates = 0.025 * np.cos(0.05 * times) + 0.02 + math.radians(0.05) + math.radians(0.01) * rng.standard_normal(len(times))
    compass = (truth + math.radians(0.2) * rng.standard_normal(len(times)) + math.pi) % (2 * math.pi) - math.pi
    params = (math.radians(0.2), math.radians(0.01), 0.1, 0.01)
    expect = reference_heading_filter(times, rates, compass, *params)
    f = vg.HeadingFilter(*params)
    assert f.estimate() is None
    for k, t in enumerate(times):
        f.propagate(float(t), float(rates[k]))
        f.correct(float(t), float(compass[k]))
        psi, bias, var = expect[k]
        assert abs((f.estimate() - psi + math.pi) % (2 * math.pi) - math.pi) <= 1e-9, k
        assert abs(f.bias() - bias) <= 1e-9 and abs(f.variance() - var) <= 1e-12 * (1 + var), k
    # Not vacuous: the bias (0.05 deg/s) was learned and the estimate beats the compass.
    assert abs(f.bias() - math.radians(0.05)) < 0.1 * math.radians(0.05)
    err = (np.array([e[0] for e in expect[1000:]]) - truth[1000:] + math.pi) % (2 * math.pi) - math.pi
    assert np.sqrt(np.mean(err**2)) < 0.25 * math.radians(0.2)
