"""The paper's drag-free closed form of the inverse (its equations 4 and 5)."""

from __future__ import annotations

import numpy as np

from cosim.physics.cable import CableModel
from cosim.planning.flatness.grid import _time_grid


def closed_form_coefficients(links: int) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The paper's recursive coefficients a^k_i and b^k_i (equal masses, no drag), k = 1..links.

    With eps = l/g and r_k the node k links above the drogue (r_0 the drogue)::

        r_k = r_0 + k l z + sum_{i=1..k} a^k_i eps^i r_0^(2i)                      (eq. 4)
        T_k = k m g z + k m r_0'' + m sum_{i=1..k-1} b^k_i eps^i r_0^(2i+2)         (eq. 5)

    from T_k = m sum_{i<k} (r_i'' + g z), |T_k| ~ k m g and r_k = r_{k-1} + l T_k/|T_k|, so that
    b^k_i = sum_{j<k} a^j_i and a^k_i = a^{k-1}_i + [i = 1] + b^k_{i-1}/k. (The extracted text
    of the paper lost digits; this is our derivation of the same structure. The paper indexes b
    with one mass fewer.)

    Returns
    -------
    a, b : list of numpy.ndarray
        ``a[k-1][i-1]`` = a^k_i (length k); ``b[k-1][i-1]`` = b^k_i (length k, last entry 0).
    """
    a: list[np.ndarray] = []
    b: list[np.ndarray] = []
    for k in range(1, links + 1):
        bk = np.zeros(k)
        for prev in a:
            bk[: prev.size] += prev
        ak = np.zeros(k)
        if a:
            ak[: a[-1].size] = a[-1]
        ak[0] += 1.0
        ak[1:] += bk[:-1] / k
        a.append(ak)
        b.append(bk)
    return a, b


def closed_form_inverse(path, model: CableModel, t_s) -> dict[str, np.ndarray]:
    """The paper's drag-free closed form: node positions and top tension from drogue derivatives.

    Linearised in the tension (|T_k| = M_k g, M_k the mass below link k) and without drag. With
    node masses m_i this is::

        r_k = r_{k-1} + l z + (l / (M_k g)) sum_{i<k} m_i r_i''

    which for equal masses reduces to the coefficients of :func:`closed_form_coefficients`;
    here it is evaluated for the model's own masses (the drogue adds to the last node). Each
    r_k is a linear combination of r_0 and its even derivatives, evaluated from the path's
    analytic derivatives (order 2n for the tow point).

    Returns
    -------
    dict
        ``positions_m`` (N, n + 1, 3) node 0 (tow point) .. n (drogue), ``top_tension_force_N``
        (N, 3) the force T_1 of the top link (the towplane feels minus this).
    """
    t = _time_grid(t_s)
    n = model.links
    l = model.link_length_m
    g = model.gravity
    masses = model.masses_kg[::-1]  # from the drogue up: masses[i] is node r_i
    # coefficient matrices: r_k = r0 + k l z + sum_i A[k, i] eps_i r0^(2i), eps_i = (l/g)^i folded in
    A = np.zeros((n + 1, n + 2))  # A[k, i]: coefficient of r0^(2i) in r_k (i = 0 is r0 itself)
    A[0, 0] = 1.0
    acc_sum = np.zeros(n + 2)  # sum_{i<k} m_i r_i'' as coefficients of r0^(2i)
    mass_sum = 0.0
    for k in range(1, n + 1):
        shifted = np.zeros(n + 2)
        shifted[1:] = A[k - 1, :-1]  # r_{k-1}'' : each r0^(2i) -> r0^(2i+2)
        acc_sum += masses[k - 1] * shifted
        mass_sum += masses[k - 1]
        A[k] = A[k - 1] + (l / (mass_sum * g)) * acc_sum
    derivs = np.stack([path.derivative(t, 2 * i) for i in range(n + 2)])  # (n+2, N, 3)
    pos = np.einsum("ki,itc->tkc", A, derivs)
    pos[:, :, 2] += l * np.arange(n + 1)[None, :]
    # horizontal: A carries r0; vertical: the path's z plus k l (derivative terms act on z too)
    total = mass_sum * g * np.array([0.0, 0.0, 1.0])[None, :] + np.einsum("i,itc->tc", acc_sum, derivs)
    return {"positions_m": pos[:, ::-1].copy(), "top_tension_force_N": total}
