"""Fractional operators against the thesis's equations and against s^α itself."""

from __future__ import annotations

from dataclasses import replace
import math

import numpy as np
import pytest
from scipy import signal

from slung_control.core.fractional import (
    FractionalOperator,
    OperatorBank,
    OperatorSpec,
    cfe,
    continuous_zpk,
    fractional_zpk,
    matsuda,
    oustaloup,
    oustaloup_tustin_sos,
    split_order,
)

W_WIDE = np.logspace(-2, 2, 401)


def errors(zpk, alpha, w):
    _, h = signal.freqs_zpk(*zpk, w)
    mag = 20 * np.log10(np.abs(h)) - 20 * alpha * np.log10(w)
    phase = np.degrees(np.unwrap(np.angle(h))) - 90 * alpha
    return np.max(np.abs(mag)), np.max(np.abs(phase))


def test_oustaloup_matches_equations_5_21_to_5_24():
    alpha, wl, wh, n = 0.37, 1e-3, 1e3, 4
    zeros, poles, gain = oustaloup(alpha, wl, wh, n)
    expected_zeros, expected_poles = [], []
    for k in range(-n, n + 1):  # written out independently of the implementation
        expected_zeros.append(-wl * (wh / wl) ** ((k + n + 0.5 * (1 - alpha)) / (2 * n + 1)))
        expected_poles.append(-wl * (wh / wl) ** ((k + n + 0.5 * (1 + alpha)) / (2 * n + 1)))
    assert len(zeros) == len(poles) == 2 * n + 1
    assert np.allclose(zeros, expected_zeros, rtol=1e-14)
    assert np.allclose(poles, expected_poles, rtol=1e-14)
    assert gain == pytest.approx(wh**alpha, rel=1e-14)


def test_oustaloup_order_7_tracks_the_half_derivative():
    zpk = fractional_zpk(0.5, "oustaloup", 1e-3, 1e3, 7)
    mag, _ = errors(zpk, 0.5, W_WIDE)
    assert mag < 0.5  # dB over [1e-2, 1e2]
    _, phase = errors(zpk, 0.5, np.logspace(math.log10(0.03), math.log10(30), 301))
    assert phase < 1.0  # deg over [0.03, 30]


def test_oustaloup_phase_error_near_the_band_edges_is_not_an_order_effect():
    """Two decades inside the band edges the phase is ~2.8° off whatever N.

    The missing slope outside [wl, wh] shifts the phase, so a 1° phase bar over [1e-2, 1e2] needs a
    wider band.
    """
    edge = [
        errors(fractional_zpk(0.5, "oustaloup", 1e-3, 1e3, n), 0.5, np.array([1e-2]))[1]
        for n in (3, 5, 7, 9)
    ]
    assert all(2.0 < e < 3.5 for e in edge)
    assert max(edge) - min(edge) < 0.5
    wider = errors(fractional_zpk(0.5, "oustaloup", 1e-5, 1e5, 9), 0.5, W_WIDE)[1]
    assert wider < 1.0


@pytest.mark.parametrize("order", [3, 7])
def test_oustaloup_beats_cfe_and_matsuda_in_magnitude(order):
    mags = {
        m: errors(fractional_zpk(0.5, m, 1e-3, 1e3, order), 0.5, W_WIDE)[0]
        for m in ("oustaloup", "cfe", "matsuda")
    }
    assert mags["oustaloup"] < mags["cfe"] and mags["oustaloup"] < mags["matsuda"]


def test_at_order_3_oustaloup_beats_both_in_phase_too():
    phases = {
        m: errors(fractional_zpk(0.5, m, 1e-3, 1e3, 3), 0.5, W_WIDE)[1]
        for m in ("oustaloup", "cfe", "matsuda")
    }
    assert phases["oustaloup"] < phases["cfe"] and phases["oustaloup"] < phases["matsuda"]


def test_first_order_cfe_is_the_known_closed_form():
    alpha = 0.3
    zeros, poles, gain = cfe(alpha, 1)
    # ((1+a) s + (1-a)) / ((1-a) s + (1+a))
    assert np.allclose(zeros, [-(1 - alpha) / (1 + alpha)])
    assert np.allclose(poles, [-(1 + alpha) / (1 - alpha)])
    assert gain == pytest.approx((1 + alpha) / (1 - alpha))


def test_cfe_is_exact_at_s_equal_one():
    _, h = signal.freqs_zpk(*cfe(0.5, 5), [1e-9])
    s = 1.0
    z, p, k = cfe(0.5, 5)
    assert abs(k * np.prod(s - z) / np.prod(s - p) - 1.0) < 1e-12


def test_matsuda_interpolates_the_power_law_at_its_sample_frequencies():
    alpha, wl, wh, order = 0.6, 1e-2, 1e2, 4
    z, p, k = matsuda(alpha, wl, wh, order)
    w = wl * (wh / wl) ** (np.arange(2 * order + 1) / (2 * order))
    values = [np.real(k * np.prod(s - z) / np.prod(s - p)) for s in w]
    assert np.allclose(values, w**alpha, rtol=1e-8)


def test_discrete_filter_matches_the_continuous_one_below_a_tenth_of_nyquist():
    spec = OperatorSpec(order=5, dt=1e-3)
    for alpha in (0.5, -0.3, 1.2):
        op = FractionalOperator(alpha, spec)
        w = np.logspace(-2, math.log10(0.1 * math.pi / spec.dt), 200)
        _, hc = signal.freqs_zpk(*continuous_zpk(alpha, spec), w)
        hd = op.frequency_response(w)
        assert np.max(np.abs(20 * np.log10(np.abs(hd / hc)))) < 0.1
        assert np.max(np.abs(np.degrees(np.angle(hd / hc)))) < 1.0


def test_integer_orders_are_the_integer_operators():
    spec = OperatorSpec(dt=1e-3, derivative_tc=0.01)
    identity = FractionalOperator(0.0, spec)
    assert [identity.step(x) for x in (1.0, -2.0, 3.5)] == [1.0, -2.0, 3.5]
    integrator = FractionalOperator(-1.0, spec)
    out = [integrator.step(1.0) for _ in range(1000)]
    assert out[-1] == pytest.approx(
        1.0 - 0.5e-3, rel=1e-9
    )  # trapezoid: ∫0^1 1 dt, first half-sample
    derivative = FractionalOperator(1.0, spec)
    ramp = [derivative.step(2.0 * k * 1e-3) for k in range(2000)]
    assert ramp[-1] == pytest.approx(2.0, rel=1e-6)  # d/dt of 2t after the filter settles
    assert split_order(1.2246) == (1, pytest.approx(0.2246))
    assert split_order(-0.3326) == (-1, pytest.approx(0.6674))


def test_batch_steps_equal_single_steps_and_freeze_keeps_the_state():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(50, 3))
    batch = FractionalOperator(0.6)
    batch.reset(np.zeros(3))
    singles = [FractionalOperator(0.6) for _ in range(3)]
    for row in x:
        yb = batch.step(row, freeze=np.array([False, False, False]))
        ys = [op.step(float(v)) for op, v in zip(singles, row)]
        assert np.allclose(yb, ys, atol=1e-12)
    before = batch.output(np.ones(3))
    batch.step(np.full(3, 5.0), freeze=np.array([True, True, True]))
    assert np.allclose(batch.output(np.ones(3)), before)


def test_a_stacked_bank_equals_each_operator_on_python_floats():
    """The tuner's stacked cascade (compiled) against every column's own operators on floats."""
    rng = np.random.default_rng(3)
    n = 5
    orders = [rng.uniform(-1.0, -0.5, n), rng.uniform(0.3, 0.9, n), np.full(n, 1.0), -np.ones(n)]
    spec = OperatorSpec()
    derivative = replace(spec, dc_zero=True)
    specs = [spec, derivative, spec, spec]
    batch = OperatorBank([FractionalOperator(a, sp) for a, sp in zip(orders, specs)])
    singles = [
        OperatorBank([FractionalOperator(float(a[c]), sp) for a, sp in zip(orders, specs)])
        for c in range(n)
    ]
    start = rng.normal(size=n)
    batch.prime(1, start)
    for c, bank in enumerate(singles):
        bank.prime(1, float(start[c]))
    for _ in range(200):
        x = rng.normal(size=(4, n))
        freeze = rng.random((4, n)) < 0.3
        yb, pending = batch.evaluate(list(x))
        batch.commit(pending, list(freeze))
        for c, bank in enumerate(singles):
            ys, pending_c = bank.evaluate([float(v) for v in x[:, c]])
            bank.commit(pending_c, [bool(f) for f in freeze[:, c]])
            assert np.allclose([y[c] for y in yb], ys, rtol=0, atol=1e-12)


def test_prime_removes_the_start_up_transient():
    op = FractionalOperator(0.57)
    op.prime(1.1)
    first = [op.step(1.1) for _ in range(5)]
    assert np.allclose(first, op.dc_gain * 1.1, rtol=1e-9)


def test_closed_form_sections_realize_scipys_tustin_oustaloup_design():
    # the swarm's closed form (eqs. 5.22-5.24 mapped root by root) against scipy's own chain,
    # continuous_zpk -> bilinear_zpk -> zpk2sos, on orders across integer boundaries and signs
    spec = OperatorSpec()
    alphas = np.array([-1.5, -1.0, -0.7, -0.3, 0.0, 0.3, 0.5, 1.0, 1.2, 1.8, 2.0, 2.6])
    batch = oustaloup_tustin_sos(alphas, spec)
    impulse = np.zeros(5000)
    impulse[0] = 1.0
    w = np.logspace(-4, np.log10(0.5 * np.pi), 200)  # rad/sample, below Tustin's zero at -1
    for alpha, sections in zip(alphas, batch):
        zeros, poles, gain = continuous_zpk(alpha, spec)
        zd, pd, kd = signal.bilinear_zpk(zeros, poles, gain, 1.0 / spec.dt)
        reference = signal.zpk2sos(zd, pd, kd, pairing="nearest") if len(pd) else None
        if reference is None:
            assert np.allclose(sections, [[1.0, 0, 0, 1.0, 0, 0]] * len(sections))
            continue
        y, y_ref = signal.sosfilt(sections, impulse), signal.sosfilt(reference, impulse)
        assert np.max(np.abs(y - y_ref)) <= 1e-9 * np.max(np.abs(y_ref)), alpha
        _, h = signal.sosfreqz(sections, w)
        _, h_zpk = signal.freqz_zpk(zd, pd, kd, w)
        np.testing.assert_allclose(h, h_zpk, rtol=1e-5)
    # each column of the batch is the design of its order alone, apart from unit sections
    for alpha, sections in zip(alphas, batch):
        alone = oustaloup_tustin_sos(np.array([alpha]), spec)[0]
        unit = np.all(sections == [1.0, 0, 0, 1.0, 0, 0], axis=1)
        kept = sections[~unit]
        assert np.array_equal(kept, alone[~np.all(alone == [1.0, 0, 0, 1.0, 0, 0], axis=1)])


def test_a_derivative_with_dc_zero_gives_nothing_for_a_constant():
    # Oustaloup's s^a alone is flat below wl at its DC gain K * prod(w'_k / w_k) = wl^a (eqs.
    # 5.22-5.24 multiplied out): a held altitude of 1.3 m gives a D output of wl^a * 1.3
    # (to 1e-3: a section's 1 + a1 + a2 = (1 - p1)(1 - p2) with p within 1e-6 of z = 1 keeps
    # about four digits in double precision, whoever computes the sections)
    spec = OperatorSpec()
    thesis = FractionalOperator(0.5715, spec)
    assert thesis.dc_gain == pytest.approx(spec.wl**0.5715, rel=1e-3)
    exact = FractionalOperator(0.5715, replace(spec, dc_zero=True))
    assert exact.dc_gain == 0.0
    for op in (thesis, exact):
        op.prime(1.3)
    held = [(thesis.step(1.3), exact.step(1.3)) for _ in range(100)]
    assert held[-1][0] == pytest.approx(spec.wl**0.5715 * 1.3, rel=1e-3)
    assert max(abs(e) for _, e in held) < 1e-9  # round-off of the primed state, not a bias
    # ... and it is still s^0.5715 in the band, as the thesis's split is, up to where the filtered
    # derivative's T_v corner (1 / 0.01 s = 100 rad/s) starts to lag
    w = np.logspace(-1, 0.5, 21)
    ideal = (1j * w) ** 0.5715
    for op in (thesis, exact):
        np.testing.assert_allclose(op.frequency_response(w), ideal, rtol=0.05)
