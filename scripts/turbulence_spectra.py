"""The sampled turbulence against the von Karman and Dryden models (issue 22): spectra and correlations.

For the field of the baseline's air (MIL-F-8785C / MIL-HDBK-1797, moderate, 2500 m: sigma = 3.02
m/s, L = 762 m von Karman, 533 m Dryden; one seed), the field is sampled along lines in many
directions and its one-dimensional spectra (Hann periodograms, averaged over the lines: the field
is isotropic) are drawn over the models' formulas, longitudinal and transverse, with the ratio
averaged over each third of a decade; then its correlation over vertical separations up to the
cable's 2250 m against f(r) and g(r). The numbers behind the figure go to a CSV beside it.

    python scripts/turbulence_spectra.py -o docs/turbulence      # about a minute

Writes ``spectra.png`` and ``bands.csv``.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.signal import periodogram  # noqa: E402

from cosim.physics.turbulence import TurbulenceField, TurbulenceSpec  # noqa: E402
from cosim.physics.turbulence.spectra import (  # noqa: E402
    band_mean_spectra,
    longitudinal_correlation,
    longitudinal_spectrum,
    transverse_correlation,
    transverse_spectrum,
)

ALTITUDE_M = 2500.0
CABLE_M = 2250.0


def line_spectra(field: TurbulenceField, dx: float, lines: int, rng: np.random.Generator, points: int = 4096):
    """Mean periodograms along random lines: k [rad/m], longitudinal, transverse [m^3/s^2]."""
    s = np.arange(points) * dx
    along = across = 0.0
    for _ in range(lines):
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        e1 = np.cross(d, [0.0, 0.0, 1.0] if abs(d[2]) < 0.9 else [1.0, 0.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(d, e1)
        u = field.velocity(rng.uniform(-1e6, 1e6, 3) + s[:, None] * d)
        k, p_l = periodogram(u @ d, fs=2 * np.pi / dx, window="hann", detrend=False)
        _, p_t = periodogram(np.column_stack([u @ e1, u @ e2]), fs=2 * np.pi / dx, window="hann", axis=0,
                             detrend=False)  # fmt: skip
        along = along + p_l / lines
        across = across + p_t.mean(axis=1) / lines
    return k, along, across


def main(argv: list[str] | None = None) -> int:
    """Draw the figure and write the band ratios (module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", type=Path, default=Path("docs/turbulence"))
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    args.output.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    rows = []
    for col, model in enumerate(("von_karman", "dryden")):
        spec = TurbulenceSpec(model, "moderate", seed=args.seed)
        field = TurbulenceField.from_spec(spec, ALTITUDE_M)
        sigma, length = field.scales.sigma_horizontal_m_s, field.scales.length_horizontal_m
        rng = np.random.default_rng(7)
        coarse = line_spectra(field, length / 8.0, 32, rng)
        fine = line_spectra(field, length / 64.0, 16, rng)
        ax = axes[0, col]
        for (k, along, across), cut in ((coarse, (0, 3.0 / length)), (fine, (3.0 / length, np.inf))):
            keep = (k > cut[0]) & (k <= cut[1])
            ax.loglog(k[keep] * length, along[keep], ",", color="C0", alpha=0.4)
            ax.loglog(k[keep] * length, across[keep], ",", color="C1", alpha=0.4)
        kk = np.logspace(-2.5, 2.5, 300) / length
        ax.loglog(kk * length, longitudinal_spectrum(model, kk, length, sigma), "C0", label="model, along")
        ax.loglog(kk * length, transverse_spectrum(model, kk, length, sigma), "C1", label="model, across")
        edges = 0.3 / length * 10.0 ** (np.arange(7) / 3.0)
        for i, (a, b) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
            k, along, across = coarse if i < 3 else fine
            band = (k >= a) & (k < b)
            ml, mt = band_mean_spectra(model, a, b, length, sigma)
            centre = np.sqrt(a * b)
            ax.loglog(centre * length, along[band].mean(), "o", color="C0", mfc="none")
            ax.loglog(centre * length, across[band].mean(), "s", color="C1", mfc="none")
            rows.append({"model": model, "k_low_rad_m": a, "k_high_rad_m": b,
                         "longitudinal_ratio": along[band].mean() / ml,
                         "transverse_ratio": across[band].mean() / mt})  # fmt: skip
        variance = field.velocity(np.random.default_rng(1).uniform(-5e5, 5e5, (100_000, 3))).var(axis=0)
        ax.set_title(f"{model}: sigma {sigma:.2f} m/s, L {length:.0f} m; variance / sigma^2 "
                     + " ".join(f"{v / sigma**2:.3f}" for v in variance), fontsize=9)  # fmt: skip
        ax.set_xlabel("k L")
        ax.set_ylabel("one-sided spectrum [m^3/s^2]")
        ax.legend(fontsize=8)
        ax = axes[1, col]
        base = np.column_stack([rng.uniform(-3e5, 3e5, (8000, 2)), np.full(8000, ALTITUDE_M)])
        r = np.linspace(0.0, CABLE_M, 19)
        u0 = field.velocity(base)
        across_r, along_r = [], []
        for ri in r:
            u1 = field.velocity(base - [0.0, 0.0, ri])
            across_r.append(np.mean(u0[:, :2] * u1[:, :2]) / sigma**2)
            along_r.append(np.mean(u0[:, 2] * u1[:, 2]) / sigma**2)
        rr = np.linspace(0.0, CABLE_M, 200)
        ax.plot(rr, transverse_correlation(model, rr, length), "C1", label="g(r), model (u, v)")
        ax.plot(rr, longitudinal_correlation(model, rr, length), "C0", label="f(r), model (w)")
        ax.plot(r, across_r, "s", color="C1", mfc="none", label="sampled u, v")
        ax.plot(r, along_r, "o", color="C0", mfc="none", label="sampled w")
        ax.set_xlabel("vertical separation r [m] (the cable: 2250 m)")
        ax.set_ylabel("correlation")
        ax.axhline(0.0, color="0.7", lw=0.5)
        ax.legend(fontsize=8)
    title = f"Sampled turbulence (seed {args.seed}, {field.mode_count} modes) against the models"
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(args.output / "spectra.png", dpi=110)
    with open(args.output / "bands.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    for row in rows:
        band = f"{row['k_low_rad_m']:.2e}-{row['k_high_rad_m']:.2e} rad/m"
        print(f"{row['model']:10s} k {band}: along {row['longitudinal_ratio']:.3f}, "
              f"across {row['transverse_ratio']:.3f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
