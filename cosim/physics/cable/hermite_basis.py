"""The quintic Hermite basis: position, velocity and acceleration between two (p, v, a) samples.

Plain arithmetic, so that one formula serves numpy arrays (:class:`cosim.planning.flatness.HermiteTrajectory`)
and compiles into the cable kernels (:func:`cosim.physics.cable.kernels.hermite`).
"""

from __future__ import annotations


def quintic_basis_formula(s, T):
    """Quintic Hermite basis on an interval of length T at fraction `s` (scalar or array).

    Returns (b, db, ddb): the weights of (p0, v0, a0, p1, v1, a1) for the position, velocity and
    acceleration. Plain arithmetic, so it serves numpy arrays and compiles under numba. T squared
    is ``T * T``, not ``T**2``: on numpy arrays the two are the same, on a Python float ``**`` calls
    ``pow``, which may differ in the last bit, and a float and an array must give the same numbers.
    """
    s2 = s * s
    s3 = s2 * s
    s4 = s3 * s
    s5 = s4 * s
    b = (
        1 - 10 * s3 + 15 * s4 - 6 * s5,
        (s - 6 * s3 + 8 * s4 - 3 * s5) * T,
        (0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5) * T * T,
        10 * s3 - 15 * s4 + 6 * s5,
        (-4 * s3 + 7 * s4 - 3 * s5) * T,
        (0.5 * s3 - s4 + 0.5 * s5) * T * T,
    )
    db = (
        (-30 * s2 + 60 * s3 - 30 * s4) / T,
        1 - 18 * s2 + 32 * s3 - 15 * s4,
        (s - 4.5 * s2 + 6 * s3 - 2.5 * s4) * T,
        (30 * s2 - 60 * s3 + 30 * s4) / T,
        -12 * s2 + 28 * s3 - 15 * s4,
        (1.5 * s2 - 4 * s3 + 2.5 * s4) * T,
    )
    ddb = (
        (-60 * s + 180 * s2 - 120 * s3) / (T * T),
        (-36 * s + 96 * s2 - 60 * s3) / T,
        1 - 9 * s + 18 * s2 - 10 * s3,
        (60 * s - 180 * s2 + 120 * s3) / (T * T),
        (-24 * s + 84 * s2 - 60 * s3) / T,
        3 * s - 12 * s2 + 10 * s3,
    )
    return b, db, ddb
