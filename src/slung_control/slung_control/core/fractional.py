"""Rational approximations of the fractional operator s^α, their discrete filters (thesis ch. 5).

Continuous approximations, each returned as ``(zeros, poles, gain)`` in rad/s, so that
H(s) = gain · Π(s − zᵢ) / Π(s − pᵢ):

* ``oustaloup(alpha, wl, wh, n)``: Oustaloup's recursive filter, thesis eqs. 5.21-5.24, with
  2n+1 zero/pole pairs; its order is n, as in the thesis (§5.2.2.3) and FOMCON. Valid for
  −1 < α < 1 (a negative α is the inverted filter the thesis uses for integrals).
* ``cfe(alpha, order)``: the continued-fraction expansion of (1+x)^α at x = s − 1 (eqs. 5.14-5.15),
  truncated to a rational function of degree ``order``. Its band cannot be chosen.
* ``matsuda(alpha, wl, wh, order)``: Matsuda's method, continued-fraction interpolation of |G(jω)|
  at 2·order+1 log-spaced frequencies of [wl, wh] (eqs. 5.16-5.20).

``FractionalOperator`` splits α into an integer and a fractional part (eq. 5.25,
s^α = s^floor(α) · s^(α − floor(α))), discretizes at the control rate (Tustin by default) and
runs as a cascade of second-order sections. Integer parts are exact: 1/s is the trapezoidal
integrator, s is the filtered derivative s/(T_v s + 1) of thesis eq. 6.7. A stateful ``step``
takes a float or an array (a batch dimension) alike.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any

import numpy as np

Zpk = tuple[np.ndarray, np.ndarray, float]


def oustaloup(alpha: float, wl: float, wh: float, n: int) -> Zpk:
    """Oustaloup's filter for s^α on [wl, wh] with 2n+1 zero/pole pairs (thesis eqs. 5.21-5.24).

    Zeros at −ω'_k, ω'_k = wl (wh/wl)^((k+n+½(1−α))/(2n+1)); poles at −ω_k,
    ω_k = wl (wh/wl)^((k+n+½(1+α))/(2n+1)), k = −n..n; gain K = wh^α.
    """
    _check_band(wl, wh)
    if not -1.0 < alpha < 1.0:
        raise ValueError(
            f"Oustaloup's filter needs -1 < alpha < 1 (split the integer part), got {alpha}"
        )
    if n < 0 or int(n) != n:
        raise ValueError(f"n must be a non-negative integer, got {n}")
    k = np.arange(-n, n + 1, dtype=float)
    ratio = wh / wl
    zero_freqs = wl * ratio ** ((k + n + 0.5 * (1.0 - alpha)) / (2 * n + 1))
    pole_freqs = wl * ratio ** ((k + n + 0.5 * (1.0 + alpha)) / (2 * n + 1))
    return -zero_freqs, -pole_freqs, float(wh**alpha)


def _cfe_terms(alpha: float, count: int) -> tuple[list[float], list[float]]:
    """Return a_k (times x) and b_k of (1+x)^α = 1 + a₁x/(b₁ + a₂x/(b₂ + ...))."""
    nums, dens = [], []
    for k in range(1, count + 1):
        if k == 1:
            nums.append(alpha)
            dens.append(1.0)
        else:
            m = k // 2
            nums.append(m - alpha if k % 2 == 0 else m + alpha)
            dens.append(2.0 if k % 2 == 0 else float(k))
    return nums, dens


def _continued_fraction(
    head: np.poly1d, nums: list[np.poly1d], dens: list[np.poly1d]
) -> tuple[np.poly1d, np.poly1d]:
    """P/Q of head + nums[0]/(dens[0] + nums[1]/(dens[1] + ...)) by the fundamental recurrences."""
    p_prev, q_prev = np.poly1d([1.0]), np.poly1d([0.0])  # A₋₁, B₋₁
    p, q = head, np.poly1d([1.0])  # A₀, B₀
    for a, b in zip(nums, dens):
        p, p_prev = b * p + a * p_prev, p
        q, q_prev = b * q + a * q_prev, q
    return p, q


def _zpk_from_polys(num: np.poly1d, den: np.poly1d) -> Zpk:
    num_c, den_c = np.trim_zeros(num.coeffs, "f"), np.trim_zeros(den.coeffs, "f")
    return np.roots(num_c), np.roots(den_c), float(num_c[0] / den_c[0])


def cfe(alpha: float, order: int) -> Zpk:
    """CFE approximation of s^α of degree ``order`` (thesis eqs. 5.14-5.15, x = s − 1)."""
    if order < 1:
        raise ValueError(f"order must be >= 1, got {order}")
    x = np.poly1d([1.0, -1.0])
    nums, dens = _cfe_terms(alpha, 2 * order)
    num, den = _continued_fraction(
        np.poly1d([1.0]), [a * x for a in nums], [np.poly1d([b]) for b in dens]
    )
    return _zpk_from_polys(num, den)


def matsuda(alpha: float, wl: float, wh: float, order: int) -> Zpk:
    """Matsuda's approximation of s^α on [wl, wh] of degree ``order`` (thesis eqs. 5.16-5.20).

    Interpolates d₀(ω) = |G(jω)| = ω^α at 2·order+1 log-spaced frequencies by a Thiele continued
    fraction H(s) = a₀ + (s − ω₀)/(a₁ + (s − ω₁)/(a₂ + ...)), a_k = d_k(ω_k).
    """
    _check_band(wl, wh)
    if order < 1:
        raise ValueError(f"order must be >= 1, got {order}")
    count = 2 * order + 1
    w = wl * (wh / wl) ** (np.arange(count) / (count - 1))
    d = w**alpha
    a = np.empty(count)
    a[0] = d[0]
    for k in range(1, count):
        d = np.where(
            np.arange(count) >= k, (w - w[k - 1]) / (d - a[k - 1] + (np.arange(count) < k)), d
        )
        a[k] = d[k]
    nums = [np.poly1d([1.0, -w[k]]) for k in range(count - 1)]
    dens = [np.poly1d([a[k]]) for k in range(1, count)]
    num, den = _continued_fraction(np.poly1d([a[0]]), nums, dens)
    return _zpk_from_polys(num, den)


def _check_band(wl: float, wh: float) -> None:
    if not (0.0 < wl < wh and math.isfinite(wh)):
        raise ValueError(f"the band needs 0 < wl < wh, got [{wl}, {wh}]")


APPROXIMATIONS = ("oustaloup", "cfe", "matsuda")


def fractional_zpk(
    alpha: float, method: str = "oustaloup", wl: float = 1e-3, wh: float = 1e3, order: int = 7
) -> Zpk:
    """Continuous approximation of s^f for the fractional part 0 ≤ f < 1 (no integer part).

    ``order`` is N for Oustaloup (2N+1 zero/pole pairs, the thesis's and FOMCON's convention)
    and the degree of the rational function for CFE and Matsuda.
    """
    if alpha == 0.0:
        return np.array([]), np.array([]), 1.0
    if method == "oustaloup":
        return oustaloup(alpha, wl, wh, order)
    if method == "cfe":
        return cfe(alpha, order)
    if method == "matsuda":
        return matsuda(alpha, wl, wh, order)
    raise ValueError(f"unknown approximation '{method}', expected one of {APPROXIMATIONS}")


def split_order(alpha: float, dc_zero: bool = False) -> tuple[int, float]:
    """(floor(α), α − floor(α)) of thesis eq. 5.25; near-integers snap to the integer.

    ``dc_zero``: an order 0 < α < 1 splits as (1, α − 1), s^α = s · s^(α−1), so the operator has
    an exact zero at s = 0 (``OperatorSpec.dc_zero``).
    """
    integer = math.floor(alpha + 1e-12)
    fraction = alpha - integer
    fraction = 0.0 if abs(fraction) < 1e-12 else fraction
    if dc_zero and integer == 0 and fraction > 0.0:
        return 1, fraction - 1.0
    return integer, fraction


@dataclass(frozen=True)
class OperatorSpec:
    """How s^α is realized: approximation, band, order, period, D filter, discretization."""

    method: str = "oustaloup"
    wl: float = 1e-3  # rad/s
    wh: float = 1e3  # rad/s
    order: int = 5  # N for Oustaloup (FOMCON's default), degree for CFE / Matsuda
    dt: float = 1e-3  # s
    derivative_tc: float = (
        0.01  # T_v of the filtered derivative s/(T_v s + 1) (thesis eq. 6.7) [s]
    )
    discretization: str = "tustin"
    #: realize 0 < α < 1 as s/(T_v s + 1) · s^(α−1), the filtered derivative of eq. 6.7 times a
    #: fractional integral: a constant input then gives exactly zero output, as a derivative
    #: must (Oustaloup's s^α alone is flat at wl^α below wl: on a measured position that is a
    #: constant force: a tuned FO z loop's ζ = 0.51, kd = 36 at 1.3 m altitude gives 1.4 N)
    dc_zero: bool = False


def continuous_zpk(alpha: float, spec: OperatorSpec) -> Zpk:
    """Return the continuous operator: integer part (exact) times the fractional approximation."""
    integer, fraction = split_order(alpha, spec.dc_zero)
    zeros, poles, gain = fractional_zpk(fraction, spec.method, spec.wl, spec.wh, spec.order)
    zeros, poles = list(zeros), list(poles)
    if integer > 0:  # (s / (T_v s + 1))^k
        zeros += [0.0] * integer
        poles += [-1.0 / spec.derivative_tc] * integer
        gain /= spec.derivative_tc**integer
    elif integer < 0:  # (1/s)^k
        poles += [0.0] * (-integer)
    return np.array(zeros, dtype=complex), np.array(poles, dtype=complex), gain


def _signal():
    """Return ``scipy.signal``, imported on first use.

    Only the designs without a closed form (CFE, Matsuda, matched) and the frequency responses
    need it; the default Oustaloup + Tustin design does not, and importing ``scipy.signal``
    costs half a second, in every process that builds a controller (each tuner worker's start).
    """
    from scipy import signal

    return signal


def discretize(zpk: Zpk, dt: float, method: str = "tustin") -> np.ndarray:
    """Second-order sections (rows b0 b1 b2 a0 a1 a2) of the discrete operator."""
    signal = _signal()
    zeros, poles, gain = zpk
    if method == "tustin":
        zd, pd, kd = signal.bilinear_zpk(zeros, poles, gain, 1.0 / dt)
    elif method == "matched":
        zd, pd = np.exp(np.asarray(zeros) * dt), np.exp(np.asarray(poles) * dt)
        zd = np.concatenate([zd, -np.ones(len(pd) - len(zd))])  # zeros at infinity to Nyquist
        kd = gain * _dc_or_unit_gain_ratio(zeros, poles, zd, pd, dt)
    else:
        raise ValueError(f"unknown discretization '{method}', expected 'tustin' or 'matched'")
    if len(pd) == 0:
        return np.array([[kd, 0.0, 0.0, 1.0, 0.0, 0.0]])
    return signal.zpk2sos(zd, pd, kd, pairing="nearest")


def _dc_or_unit_gain_ratio(zc, pc, zd, pd, dt) -> float:
    """Return the gain matching the matched-pole-zero filter to the continuous one at 1/(10 dt)."""
    w = 0.1 / dt
    signal = _signal()
    _, hc = signal.freqs_zpk(zc, pc, 1.0, [w])
    _, hd = signal.freqz_zpk(zd, pd, 1.0, [w * dt])
    return float(abs(hc[0]) / abs(hd[0]))


def closed_form(spec: OperatorSpec) -> bool:
    """Whether ``spec`` is designed by ``oustaloup_tustin_sos`` (Oustaloup with Tustin)."""
    return spec.method == "oustaloup" and spec.discretization == "tustin"


def design_sos(alpha: float, spec: OperatorSpec) -> np.ndarray:
    """Sections of one operator s^α: the closed form where it applies, else ``discretize``.

    One design for the node's operator and the tuner's batch column of the same order, so the
    two compute the same numbers.
    """
    if closed_form(spec):
        return oustaloup_tustin_sos(np.array([alpha]), spec)[0]
    return discretize(continuous_zpk(alpha, spec), spec.dt, spec.discretization)


def batch_sos(alphas: np.ndarray, spec: OperatorSpec) -> np.ndarray:
    """(N, S, 6) sections for N orders, padded with unit sections to the longest cascade.

    Oustaloup with Tustin (the thesis's operators, the tuner's every particle) is designed for
    all N at once in closed form (``oustaloup_tustin_sos``); the other approximations one
    distinct order at a time through ``discretize``.
    """
    alphas = np.asarray(alphas, dtype=float)
    if closed_form(spec):
        return oustaloup_tustin_sos(alphas, spec)
    cache: dict[float, np.ndarray] = {}
    for a in alphas.tolist():
        if a not in cache:
            cache[a] = discretize(continuous_zpk(a, spec), spec.dt, spec.discretization)
    sections = max(len(v) for v in cache.values())
    out = np.tile(UNIT_SECTION, (len(alphas), sections, 1))
    for i, a in enumerate(alphas.tolist()):
        out[i, : len(cache[a])] = cache[a]
    return out


UNIT_SECTION = np.array([1.0, 0.0, 0.0, 1.0, 0.0, 0.0])


def _tustin_root(s_root: np.ndarray, dt: float) -> np.ndarray:
    """Return z = (1 + s·dt/2) / (1 − s·dt/2), a real s-plane root's image under Tustin."""
    return (1.0 + 0.5 * dt * s_root) / (1.0 - 0.5 * dt * s_root)


def _even(roots: np.ndarray) -> np.ndarray:
    """``roots`` (N, m) with a root at z = 0 appended when m is odd (a first-order section)."""
    if roots.shape[1] % 2 == 0:
        return roots
    return np.concatenate([roots, np.zeros((len(roots), 1))], axis=1)


def oustaloup_tustin_sos(alphas: np.ndarray, spec: OperatorSpec) -> np.ndarray:
    """(N, S, 6) Tustin sections of s^α = s^k · s^f (eq. 5.25) for N orders, vectorized.

    The fractional part's 2n+1 real zero/pole pairs come straight from eqs. 5.22-5.24 (zero
    ω'_i, pole ω_i, gain wh^f; none when no column has a fractional part, unit sections for a
    column without one in a batch that has); the integer part adds k pairs (zero 0, pole −1/T_v)
    for k > 0 or |k| pairs (pole 0, Tustin's zero at z = −1) for k < 0. Every root is real, so
    each maps on its own (``_tustin_root``) and the discrete gain is K·Π(2/dt − z)/Π(2/dt − p),
    as ``scipy.signal.bilinear_zpk`` computes it. Pairs i and i+1 (neighbours in frequency)
    share a section, the integer part's pairs get sections of their own (so a differentiator's
    zero at z = 1 stays exact), and the gain goes on a column's first section that is not a
    unit: a batch column is its order's design alone plus exact unit sections, so it computes
    the same numbers. The same transfer function as ``discretize(continuous_zpk(α))``, checked
    against it in tests.
    """
    alphas = np.asarray(alphas, dtype=float)
    n, dt, fs2 = spec.order, spec.dt, 2.0 / spec.dt
    _check_band(spec.wl, spec.wh)
    integer = np.floor(alphas + 1e-12)
    fraction = alphas - integer
    fraction = np.where(np.abs(fraction) < 1e-12, 0.0, fraction)
    if spec.dc_zero:  # s^α = s · s^(α−1) for 0 < α < 1 (``split_order``)
        moved = (integer == 0.0) & (fraction > 0.0)
        integer, fraction = (
            np.where(moved, 1.0, integer),
            np.where(moved, fraction - 1.0, fraction),
        )
    # no fractional part in any column (integer orders: IO): no fractional pairs at all
    k = np.arange(-n, n + 1, dtype=float)[None, :] if np.any(fraction) else np.empty((1, 0))
    ratio = spec.wh / spec.wl
    f = fraction[:, None]
    zeros_s = -spec.wl * ratio ** ((k + n + 0.5 * (1.0 - f)) / (2 * n + 1))
    poles_s = -spec.wl * ratio ** ((k + n + 0.5 * (1.0 + f)) / (2 * n + 1))
    gain = spec.wh**fraction * np.prod((fs2 - zeros_s) / (fs2 - poles_s), axis=1)
    integer_column = (fraction == 0.0)[:, None]  # its fractional pairs cancel: make them units
    order = integer.astype(int)
    extra = int(np.max(np.abs(order))) if len(order) else 0
    idx = np.arange(extra)[None, :]
    derivative = (order[:, None] > idx).astype(float)  # zero at s = 0, pole at −1/T_v
    integral = (-order[:, None] > idx).astype(float)  # pole at s = 0, Tustin zero at z = −1
    pole_tv = _tustin_root(np.array(-1.0 / spec.derivative_tc), dt)
    tv_gain = fs2 / (fs2 + 1.0 / spec.derivative_tc) / spec.derivative_tc  # per derivative pair
    gain = gain * tv_gain ** np.maximum(order, 0) * (0.5 * dt) ** np.maximum(-order, 0)
    zd_frac = np.where(integer_column, 0.0, _tustin_root(zeros_s, dt))
    pd_frac = np.where(integer_column, 0.0, _tustin_root(poles_s, dt))
    zd = np.concatenate([_even(zd_frac), _even(derivative - integral)], axis=1)
    pd = np.concatenate([_even(pd_frac), _even(derivative * pole_tv + integral)], axis=1)
    if zd.shape[1] == 0:  # s^0: the gain alone, one section
        zd = pd = np.zeros((len(alphas), 2))
    z1, z2, p1, p2 = zd[:, 0::2], zd[:, 1::2], pd[:, 0::2], pd[:, 1::2]
    one = np.ones_like(z1)
    sos = np.stack([one, -(z1 + z2), z1 * z2, one, -(p1 + p2), p1 * p2], axis=2)
    # the gain on each column's first section that is not a unit, as its order alone has it
    unit = (z1 == 0.0) & (z2 == 0.0) & (p1 == 0.0) & (p2 == 0.0)
    first = np.argmax(~unit, axis=1)
    sos[np.arange(len(alphas)), first, :3] *= gain[:, None]
    return sos


class FractionalOperator:
    """Discrete s^α as a cascade of second-order sections (direct form II transposed).

    ``step(x)`` accepts a float (one controller) or an array (a batch) and keeps the state of
    that shape; ``freeze=True`` returns the output without advancing the state (anti-windup).
    With an array of orders (one per batch column, the tuner) every section's coefficients are
    arrays (cascades padded with unit sections to one length), so a batch column computes exactly
    what the single operator of its order computes, to the last bit.
    """

    def __init__(self, alpha: Any, spec: OperatorSpec = OperatorSpec()):
        """``alpha`` a float (one operator) or an array (one order per batch column, the tuner)."""
        self.alpha = alpha
        self.spec = spec
        if np.ndim(alpha) == 0:
            self.sos = design_sos(float(alpha), spec)
            sos = self.sos / self.sos[:, 3:4]
            self._coeffs = [
                tuple(float(c) for c in (row[0], row[1], row[2], row[4], row[5])) for row in sos
            ]
        else:
            self.sos = batch_sos(np.asarray(alpha, dtype=float), spec)
            sos = self.sos / self.sos[:, :, 3:4]
            self._coeffs = [
                tuple(sos[:, k, j].copy() for j in (0, 1, 2, 4, 5)) for k in range(sos.shape[1])
            ]
        self.reset()

    @property
    def sections(self) -> list[tuple]:
        """Each second-order section's (b0, b1, b2, a1, a2), a0 = 1 (floats; arrays: a batch)."""
        return self._coeffs

    def reset(self, value: Any = 0.0) -> None:
        """Zero state (shape of ``value`` for a batch)."""
        zero = value * 0.0
        self._state = [(zero, zero) for _ in self._coeffs]

    def prime(self, x0: Any, where: np.ndarray | None = None) -> None:
        """Set the state as if the input had been ``x0`` forever (no start-up transient).

        With ``where`` (a batch mask) only those columns.

        Needs a finite DC gain in every section; an integrator (a pole at z = 1) cannot be primed.
        """
        previous = self._state
        x = x0
        state = []
        for coeffs in self._coeffs:
            singular = np.abs(1.0 + coeffs[3] + coeffs[4]) < 1e-12
            if where is not None:  # other columns (an integrator, say) are left as they are
                singular = singular & where
            if np.any(singular):
                raise ValueError("an operator with an integrator has no steady state to prime")
            with np.errstate(divide="ignore", invalid="ignore"):  # the columns left as they are
                x, after = section_prime(coeffs, x)
            state.append(after)
        if where is not None:
            state = [
                (np.where(where, new[0], old[0]), np.where(where, new[1], old[1]))
                for old, new in zip(previous, state)
            ]
        self._state = state

    @classmethod
    def stack(cls, operators: list["FractionalOperator"], n: int) -> "StackedOperator":
        """Return one operator over (k·N,) arrays running k operators on N columns each.

        Their sections (padded with unit sections) and states laid end to end, the arithmetic per
        element
        unchanged.
        """
        unit = (1.0, 0.0, 0.0, 0.0, 0.0)
        sections = max(len(op._coeffs) for op in operators)

        def column(values):
            return np.concatenate(
                [np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in values]
            )

        stacked = StackedOperator.__new__(StackedOperator)
        stacked.alpha = [op.alpha for op in operators]
        stacked.spec = operators[0].spec
        stacked.sos = None
        coeffs, state = [], []
        for k in range(sections):
            rows = [op._coeffs[k] if k < len(op._coeffs) else unit for op in operators]
            states = [op._state[k] if k < len(op._state) else (0.0, 0.0) for op in operators]
            coeffs.append(tuple(column([r[j] for r in rows]) for j in range(5)))
            state.append((column([st[0] for st in states]), column([st[1] for st in states])))
        stacked._coeffs = coeffs
        stacked._coeff_array = np.ascontiguousarray(
            np.array(coeffs, dtype=float).reshape(len(coeffs), 5, -1)
        )
        stacked._state = state
        return stacked

    @property
    def dc_gain(self) -> float:
        """Gain at z = 1 (inf for an integrator)."""
        gain = 1.0
        for b0, b1, b2, a1, a2 in self._coeffs:
            den = 1.0 + a1 + a2
            gain *= (b0 + b1 + b2) / den if abs(den) > 1e-12 else math.inf
        return gain

    def output(self, x: Any) -> Any:
        """Output for input ``x`` without changing the state."""
        return self.evaluate(x)[0]

    def step(self, x: Any, freeze: Any = False) -> Any:
        """Filter one sample; where ``freeze`` is true the state is left unchanged."""
        y, pending = self.evaluate(x)
        self.commit(pending, freeze)
        return y

    def evaluate(self, x: Any) -> tuple[Any, Any]:
        """Output for ``x`` and the state it would leave (``commit`` makes it current)."""
        y = x
        pending = []
        for coeffs, state in zip(self._coeffs, self._state):
            y, after = section_step(coeffs, state, y)
            pending.append(after)
        return y, pending

    def commit(self, pending: list, freeze: Any = False) -> None:
        """Make ``pending`` the state, except where ``freeze`` is true (anti-windup)."""
        if freeze is False or freeze is None:
            self._state = pending
        elif isinstance(freeze, np.ndarray):
            self._state = [
                (np.where(freeze, old[0], new[0]), np.where(freeze, old[1], new[1]))
                for old, new in zip(self._state, pending)
            ]
        elif not freeze:
            self._state = pending

    def frequency_response(self, w: np.ndarray) -> np.ndarray:
        """Discrete frequency response at angular frequencies ``w`` [rad/s]."""
        _, h = _signal().sosfreqz(self.sos, worN=np.asarray(w) * self.spec.dt)
        return h


def section_step(coeffs, state, x):
    """One sample of a direct-form-II-transposed section: its output and the state it leaves.

    ``coeffs`` (b0, b1, b2, a1, a2) with a0 = 1, ``state`` (s1, s2); floats or arrays alike.
    """
    b0, b1, b2, a1, a2 = coeffs
    s1, s2 = state
    y = b0 * x + s1
    return y, (b1 * x - a1 * y + s2, b2 * x - a2 * y)


def section_prime(coeffs, x):
    """Return a section's output and state after a constant input ``x`` forever (steady state).

    ``coeffs`` as ``section_step``'s; floats or arrays alike. The DC gain (b0 + b1 + b2) /
    (1 + a1 + a2) must be finite (no pole at z = 1).
    """
    b0, b1, b2, a1, a2 = coeffs
    y = (b0 + b1 + b2) / (1.0 + a1 + a2) * x
    return y, ((b1 + b2) * x - (a1 + a2) * y, b2 * x - a2 * y)


class StackedOperator(FractionalOperator):
    """k operators over N columns each as one cascade on (S, ·, k·N) arrays (``stack``).

    ``evaluate`` runs ``section_step`` on the arrays, section after section (the tuner's batch
    loop runs the same function compiled, column by column: ``slung_tuning.batch_loop``),
    and ``commit`` is one masked copy; the state is an (S, 2, k·N) array that ``prime`` and
    ``reset`` see as the list of (s1, s2) rows every operator has.
    """

    @property
    def _state(self) -> list:
        return [(rows[0], rows[1]) for rows in self._state_array]

    @_state.setter
    def _state(self, rows: list) -> None:
        shape = (len(rows), 2, self._coeff_array.shape[2])
        self._state_array = np.array(  # a writable copy (``arrays``' users advance it)
            np.broadcast_to(np.array(rows, dtype=float).reshape(len(rows), 2, -1), shape)
        )

    def evaluate(self, x: Any) -> tuple[Any, Any]:
        """Output for the (k·N,) inputs ``x`` and the pending (S, 2, k·N) state."""
        y = np.asarray(x, dtype=float)
        pending = np.empty_like(self._state_array)
        for s, (coeffs, state) in enumerate(zip(self._coeff_array, self._state_array)):
            y, (pending[s, 0], pending[s, 1]) = section_step(coeffs, state, y)
        return y, pending

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the (S, 5, k·N) coefficients and the (S, 2, k·N) state.

        The tuner's compiled loop (``slung_tuning.batch_loop``) reads them per column and
        advances the state in place.
        """
        return self._coeff_array, self._state_array

    def commit(self, pending: Any, freeze: Any = False) -> None:
        """Make ``pending`` the state, except in the columns where ``freeze`` is true."""
        if freeze is False or freeze is None:
            self._state_array = pending
        else:
            self._state_array = np.where(freeze, self._state_array, pending)


class OperatorBank:
    """Several operators stepped together (a controller's nine).

    One controller (float inputs): each operator steps on its own, on Python floats. A batch
    (array inputs): the operators are stacked into one cascade over (k·N,) arrays
    (``FractionalOperator.stack``), so a step costs one set of numpy calls for all k operators
    instead of k — with the same arithmetic per element, so a column equals the single run.
    """

    def __init__(self, operators: list[FractionalOperator]):
        self.operators = operators
        self._stacked: FractionalOperator | None = None
        self._n = 0

    def _stack_for(self, values) -> FractionalOperator | None:
        if self._stacked is None:
            if type(values[0]) is float:  # noqa: E721  the single controller's fast path
                return None
            sizes = [np.size(v) for v in values if isinstance(v, np.ndarray)]
            if not sizes:
                return None
            self._n = sizes[0]
            self._stacked = FractionalOperator.stack(self.operators, self._n)
        return self._stacked

    def _column(self, values) -> np.ndarray:
        """Return the k inputs (length-N arrays or scalars) laid end to end."""
        n = self._n
        if all(type(v) is np.ndarray and v.shape == (n,) for v in values):  # noqa: E721
            return np.concatenate(values)
        return np.concatenate([np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in values])

    @property
    def stacked(self) -> "StackedOperator | None":
        """The batch's stacked cascade (None for one controller or before the first step)."""
        return self._stacked

    def reset(self) -> None:
        """Zero every state."""
        for op in self.operators:
            op.reset()
        self._stacked = None

    def prime(self, index: int, value: Any) -> None:
        """``FractionalOperator.prime`` of operator ``index``."""
        stacked = self._stack_for([value])
        if stacked is None:
            self.operators[index].prime(value)
            return
        mask = np.zeros((len(self.operators), self._n), dtype=bool)
        mask[index] = True
        stacked.prime(self._column([value] * len(self.operators)), where=mask.ravel())

    def evaluate(self, inputs: list) -> tuple[list, Any]:
        """Every operator's output for its input, and the pending state (``commit`` applies it)."""
        stacked = self._stack_for(inputs)
        if stacked is None:
            outputs, pending = [], []
            for op, x in zip(self.operators, inputs):
                y, p = op.evaluate(x)
                outputs.append(y)
                pending.append(p)
            return outputs, pending
        y, pending = stacked.evaluate(self._column(inputs))
        return y.reshape(len(self.operators), self._n), pending  # row k: operator k's outputs

    def commit(self, pending: Any, freeze: list) -> None:
        """Apply ``pending`` except where an operator's ``freeze`` (bool or mask) is true."""
        if self._stacked is None:
            for op, p, f in zip(self.operators, pending, freeze):
                op.commit(p, f)
            return
        n, mask = self._n, None
        for i, f in enumerate(freeze):
            if f is False or (type(f) is bool and not f):  # noqa: E721
                continue
            if mask is None:
                mask = np.zeros(len(self.operators) * n, dtype=bool)
            mask[i * n : (i + 1) * n] = f
        self._stacked.commit(pending, False if mask is None else mask)
