"""Bode comparison of the s^α approximations (thesis §5.2.3, figs. 5.4 and 5.5). ROS-free."""

from __future__ import annotations

import pathlib

import numpy as np
from scipy import signal

from slung_control.core.fractional import APPROXIMATIONS, fractional_zpk

ORDERS = (1, 3, 7)
BAND = (1e-3, 1e3)


def approximation_errors(
    alpha: float, order: int, w: np.ndarray
) -> dict[str, tuple[float, float]]:
    """Worst magnitude [dB] and phase [deg] error against s^α over ``w`` for each method."""
    out = {}
    for method in APPROXIMATIONS:
        _, h = signal.freqs_zpk(*fractional_zpk(alpha, method, *BAND, order), w)
        mag = 20 * np.log10(np.abs(h)) - 20 * alpha * np.log10(w)
        phase = np.degrees(np.unwrap(np.angle(h))) - 90.0 * alpha
        out[method] = (float(np.max(np.abs(mag))), float(np.max(np.abs(phase))))
    return out


def write_approx_report(out: pathlib.Path, alpha: float = 0.5) -> str:
    """Figures ``approx_order_{1,3,7}.png`` and ``approx.md``; returns the markdown."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    w = np.logspace(-4, 4, 800)
    lines = [
        f"# Approximations of s^{alpha} over [{BAND[0]:g}, {BAND[1]:g}] rad/s (thesis §5.2.3)",
        "",
        "Order: N of Oustaloup (2N+1 zero/pole pairs), degree for CFE and Matsuda.",
        "",
        "| order | band of the error | Oustaloup mag / phase | CFE mag / phase | Matsuda mag / "
        "phase |",
        "|---|---|---|---|---|",
    ]
    for order in ORDERS:
        fig, (ax_m, ax_p) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        ax_m.semilogx(w, 20 * alpha * np.log10(w), "k", lw=2, label=f"s^{alpha}")
        ax_p.semilogx(w, np.full_like(w, 90 * alpha), "k", lw=2)
        for method in APPROXIMATIONS:
            _, h = signal.freqs_zpk(*fractional_zpk(alpha, method, *BAND, order), w)
            ax_m.semilogx(w, 20 * np.log10(np.abs(h)), label=method)
            ax_p.semilogx(w, np.degrees(np.unwrap(np.angle(h))))
        (
            ax_m.set_ylabel("magnitude [dB]"),
            ax_p.set_ylabel("phase [deg]"),
            ax_p.set_xlabel("ω [rad/s]"),
        )
        ax_m.legend(), ax_m.grid(True, which="both"), ax_p.grid(True, which="both")
        fig.suptitle(f"s^{alpha}: order {order} (cf. thesis figs. 5.4/5.5)")
        fig.tight_layout()
        fig.savefig(out / f"approx_order_{order}.png", dpi=90)
        plt.close(fig)
        for low, high in ((1e-2, 1e2), (1e-1, 1e1)):
            errors = approximation_errors(
                alpha, order, np.logspace(np.log10(low), np.log10(high), 400)
            )
            cells = " | ".join(
                f"{errors[m][0]:.2f} dB / {errors[m][1]:.2f}°" for m in APPROXIMATIONS
            )
            lines.append(f"| {order} | [{low:g}, {high:g}] | {cells} |")
    lines += [""] + [f"![order {o}](approx_order_{o}.png)" for o in ORDERS]
    text = "\n".join(lines) + "\n"
    (out / "approx.md").write_text(text)
    return text
