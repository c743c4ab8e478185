"""The sampled-data loop as one kernel: compiled by numba, or plain Python (same source).

:func:`closed_loop` runs the loop described in :mod:`muarc.sim.loop` on one
:class:`~muarc.sim.kernel_args.LoopArgs` that :func:`muarc.sim.simulate` builds: a
record of the run's scalars (read by name, ``s["u_max"]``) and named tuples of arrays
(``a.plant.Phi``, ``a.outputs.u``, ...).  It is compiled lazily (first run) with the
explicit signature of :func:`muarc.sim.kernel_args.numba_signature` and cached on
disk; the estimator step is passed as a first-class function (the estimator step
protocol of :mod:`muarc.adaptive.estimator`), so any estimator kernel works with the
one cached loop.  :func:`closed_loop_ls` is the same loop with the built-in
projection LS step bound statically (the compiler inlines it: no indirect call per
sample).  Both are one source, :func:`_run`.  The kernel skips the zeros outside each
row's band of the (block-diagonal or quasi-triangular) state matrices it is given.

Each call runs the samples ``[i0, i1)`` and returns the number completed (``i1``, or
the sample of divergence).  The loop's state lives in ``args.state`` (float64 arrays
and a record of scalars, updated in place): the call at ``i0 = 0`` starts it from the
initial values, later calls continue it, so ``[0, a)`` then ``[a, N)`` gives the
numbers of one run over ``[0, N)``.
"""

from __future__ import annotations

import math

import numpy as np

from muarc._jit import FAST_FP, njit
from muarc.adaptive.estimator import projection_ls_step

__all__ = ["closed_loop", "closed_loop_ls", "row_band"]


@njit
def row_band(M: np.ndarray) -> np.ndarray:
    """``[first, last + 1)`` of the nonzeros of each row, shape (rows, 2) (loops skip the rest).

    Examples
    --------
    >>> import numpy as np
    >>> row_band(np.array([[1.0, 2.0, 0.0], [0.0, 0.0, 3.0]])).tolist()
    [[0, 2], [2, 3]]
    """
    n = M.shape[0]
    out = np.zeros((n, 2), dtype=np.int64)
    for r in range(n):
        lo = 0
        while lo < M.shape[1] and M[r, lo] == 0.0:
            lo += 1
        hi = M.shape[1]
        while hi > lo and M[r, hi - 1] == 0.0:
            hi -= 1
        out[r, 0] = lo
        out[r, 1] = hi
    return out


@njit(inline="always", fastmath=FAST_FP)
def _forces(y: float, v1: float, v2: float, s) -> tuple[float, float]:
    # f1 = -a1 atan(beta v1) + Fdis + r_a sin(w y), f2 = -a2 atan(beta v2) (eq. 1 at each guideway)
    f1 = -s["a1"] * math.atan(s["beta"] * v1) + s["fdis"]
    if s["ripple_a"] != 0.0:
        f1 += s["ripple_a"] * math.sin(s["ripple_w"] * y)
    f2 = -s["a2"] * math.atan(s["beta"] * v2)
    return f1, f2


@njit(inline="always", fastmath=FAST_FP)
def _row_dot(M: np.ndarray, r: int, x: np.ndarray) -> float:
    s = 0.0
    for j in range(x.shape[0]):
        s += M[r, j] * x[j]
    return s


@njit(inline="always", fastmath=FAST_FP)
def _band_dot(M: np.ndarray, band: np.ndarray, r: int, x: np.ndarray) -> float:
    # row r of M @ x over its band [band[r, 0], band[r, 1]); the 1x1 and 2x2 blocks of a
    # real modal form (most rows) without an inner loop, which the compiler handles poorly
    lo = band[r, 0]
    w = band[r, 1] - lo
    if w == 2:
        return M[r, lo] * x[lo] + M[r, lo + 1] * x[lo + 1]
    if w == 1:
        return M[r, lo] * x[lo]
    s = 0.0
    for j in range(lo, band[r, 1]):
        s += M[r, j] * x[j]
    return s


@njit(inline="always", fastmath=FAST_FP)
def _substep(x, z, o, up, s, pl, ps, forced) -> None:
    """Exponential Heun (ETD2RK) step: predictor with f held, corrector with f linear.

    ``o`` carries the outputs ``Cout @ x`` (y, v1, v2) from one sub-step to the next:
    the predictor is ``z = Phi x + Gu up + GE f``, the corrector ``x+ = z + G1 d``, so
    ``Cout @ x+ = Cout @ z + CG1 d`` needs no second product with the state.
    """
    n = x.shape[0]
    GE, G1, CG1 = pl.GE, pl.G1, pl.CG1
    f1, f2 = _forces(o[0], o[1], o[2], s)
    for r in range(n):
        v = pl.Gu[r] * up + _band_dot(pl.Phi, ps, r, x)
        if forced[r]:  # rows the guideway forces enter (others: structural zeros)
            v += GE[r, 0] * f1 + GE[r, 1] * f2
        z[r] = v
    p0 = _row_dot(pl.Cout, 0, z)
    p1 = _row_dot(pl.Cout, 1, z)
    p2 = _row_dot(pl.Cout, 2, z)
    g1, g2 = _forces(p0, p1, p2, s)
    d1 = g1 - f1
    d2 = g2 - f2
    for r in range(n):
        x[r] = z[r] + (G1[r, 0] * d1 + G1[r, 1] * d2) if forced[r] else z[r]
    o[0] = p0 + (CG1[0, 0] * d1 + CG1[0, 1] * d2)
    o[1] = p1 + (CG1[1, 0] * d1 + CG1[1, 1] * d2)
    o[2] = p2 + (CG1[2, 0] * d1 + CG1[2, 1] * d2)


def closed_loop(args, i0, i1, step):
    """Run samples ``[i0, i1)`` of the loop with the estimator step ``step``.

    Parameters
    ----------
    args : muarc.sim.kernel_args.LoopArgs
        Settings, plant, feedback, estimator, signals, outputs (written) and the loop
        state (read at ``i0 > 0``, written).
    i0, i1 : int
        The samples to run (a span of ``[0, N)``).
    step : callable
        Estimator step ``step(theta, state, phi, u_f, Ts, params) -> eps``.

    Returns
    -------
    int
        Number of samples completed (``i1``, or the sample at which the loop diverged).

    Examples
    --------
    :func:`muarc.sim.simulate` packs the arguments and calls the kernel (its example
    runs it):

    >>> from muarc.sim.loop_kernel import closed_loop
    >>> n_done = closed_loop(args, 0, args.signals.yd.size, step)  # doctest: +SKIP
    """
    return _run(args, i0, i1, step)


def closed_loop_ls(args, i0, i1):
    """:func:`closed_loop` with the projection LS step bound statically (no ``step`` argument).

    Parameters
    ----------
    args : muarc.sim.kernel_args.LoopArgs
        As :func:`closed_loop`; ``args.estimator.params`` are those of
        :func:`muarc.adaptive.projection_ls_step`.
    i0, i1 : int
        The samples to run.

    Returns
    -------
    int
        Number of samples completed.

    Examples
    --------
    :func:`muarc.sim.simulate` calls it for the built-in estimator:

    >>> from muarc.sim.loop_kernel import closed_loop_ls
    >>> n_done = closed_loop_ls(args, 0, args.signals.yd.size)  # doctest: +SKIP
    """
    return _run(args, i0, i1, projection_ls_step)


@njit(inline="always")
def _start(a, o) -> None:
    # the state at k = 0: plant at x0, controller at rest, theta0, filters at rest at y0
    st, pl, es = a.state, a.plant, a.estimator
    st.x[:] = pl.x0
    st.xk[:] = 0.0
    st.theta[:] = es.theta0
    st.est[:, :] = es.state0
    for r in range(3):
        o[r] = _row_dot(pl.Cout, r, st.x)
    c = st.scalars[0]
    c["zy0"] = a.settings[0]["y0"]
    c["zy1"] = c["zs0"] = c["zs1"] = c["zu0"] = c["zu1"] = 0.0
    c["ym_prev"] = c["u_prev"] = c["up_last"] = 0.0


@njit(inline="always", fastmath=FAST_FP)
def _run(a, i0, i1, step):
    # the loop of both entry points (inlined into each: one source, two compiled loops)
    # one function: one loop, its carried state in locals (a call per sample would cost)
    s = a.settings[0]
    N, n_sub, adapt, delay = s["n_samples"], s["n_sub"], s["adapt"] != 0, s["delay"] != 0
    umax, emax, beta_c, Ts, q, Dk = s["u_max"], s["e_max"], s["beta_c"], s["Ts"], s["q"], s["D_k"]
    pl, fb, es, sg, out, stt = a.plant, a.feedback, a.estimator, a.signals, a.outputs, a.state
    x, xk, th, st = stt.x, stt.xk, stt.theta, stt.est
    n, nk, p = x.shape[0], xk.shape[0], th.shape[0]
    Ak, Bk, Ck, Bawk, regmap, phid = fb.Ak, fb.Bk, fb.Ck, fb.Bawk, es.regmap, sg.phid
    same = pl.x0.shape[0] == n and Ak.shape[0] == nk and es.theta0.shape[0] == p
    if not (same and st.shape[0] == es.state0.shape[0] and st.shape[1] == es.state0.shape[1]):
        raise ValueError("args.state must have the shapes of x0, Ak, theta0 and state0")
    ps = row_band(pl.Phi)
    ks = row_band(Ak)
    forced = np.zeros(n, dtype=np.bool_)
    for r in range(n):
        forced[r] = (pl.GE[r, 0] != 0.0 or pl.GE[r, 1] != 0.0 or pl.G1[r, 0] != 0.0
                     or pl.G1[r, 1] != 0.0)  # fmt: skip
    xn = np.empty(n)
    o = np.empty(3)  # outputs Cout @ x, carried by _substep
    xkn = np.empty(nk)
    phi = np.empty(p)
    plain = p == 4
    for r in range(p):
        for c in range(4):
            plain = plain and regmap[r, c] == (1.0 if r == c else 0.0)
    basis = np.empty(4)
    if i0 == 0:
        _start(a, o)
    c = stt.scalars[0]
    if i0 > 0:  # resume where the previous span stopped
        o[0], o[1], o[2] = c["o_y"], c["o_v1"], c["o_v2"]
    # Hf filter states [Hf w, s Hf w] of the position, Sf(v_m) and the held input
    zy0, zy1, zs0, zs1, zu0, zu1 = c["zy0"], c["zy1"], c["zs0"], c["zs1"], c["zu0"], c["zu1"]
    ym_prev = c["ym_prev"]
    u_prev = c["u_prev"]  # last computed u (for the delay)
    up_last = c["up_last"]  # u held over the previous period
    inv_q = 1.0 / q if q > 0.0 else 0.0  # products in the loop, not divisions
    inv_ts = 1.0 / Ts
    i1 = min(i1, N)
    for i in range(i0, i1):
        y = o[0]
        ym = y + sg.noise[i]
        if q > 0.0:
            ym = q * np.rint(ym * inv_q)
        vm = 0.0 if i == 0 else (ym - ym_prev) * inv_ts
        ym_old = ym_prev
        ym_prev = ym
        e = ym - sg.yd[i]
        if not (math.isfinite(y) and abs(e) <= emax):
            return i
        w = -e
        ufb = Dk * w
        for j in range(nk):
            ufb += Ck[j] * xk[j]
        uff = 0.0
        for j in range(p):
            uff -= phid[i, j] * th[j]
        ucmd = uff + ufb
        u = -umax if ucmd < -umax else (umax if ucmd > umax else ucmd)
        out.y[i] = y
        out.v1[i] = o[1]
        out.v2[i] = o[2]
        out.y_meas[i] = ym
        out.u[i] = u
        out.u_cmd[i] = ucmd
        out.u_ff[i] = uff
        out.u_fb[i] = ufb
        for j in range(p):
            out.theta[i, j] = th[j]
        out.flags[i] = 1 if u != ucmd else 0
        for r in range(nk):
            xkn[r] = _band_dot(Ak, ks, r, xk) + Bk[r] * w + Bawk[r] * (u - ucmd)
        for r in range(nk):
            xk[r] = xkn[r]
        up = u_prev if delay else u
        u_prev = u
        if adapt:
            if i > 0:  # filters over [t_k-1, t_k] (muarc.adaptive.filter_matrices)
                sfv = math.atan(beta_c * vm)
                t0 = (
                    s["hf_p00"] * zy0 + s["hf_p01"] * zy1 + s["hf_ga0"] * ym_old + s["hf_gb0"] * ym
                )
                zy1 = (
                    s["hf_p10"] * zy0 + s["hf_p11"] * zy1 + s["hf_ga1"] * ym_old + s["hf_gb1"] * ym
                )
                zy0 = t0
                t0 = s["hf_p00"] * zs0 + s["hf_p01"] * zs1 + s["hf_g0"] * sfv
                zs1 = s["hf_p10"] * zs0 + s["hf_p11"] * zs1 + s["hf_g1"] * sfv
                zs0 = t0
                t0 = s["hf_p00"] * zu0 + s["hf_p01"] * zu1 + s["hf_g0"] * up_last
                zu1 = s["hf_p10"] * zu0 + s["hf_p11"] * zu1 + s["hf_g1"] * up_last
                zu0 = t0
            h1 = s["hf_c10"] * zy0 + s["hf_c11"] * zy1 + s["hf_c12"] * ym  # s Hf y
            h2 = s["hf_c20"] * zy0 + s["hf_c21"] * zy1 + s["hf_c22"] * ym  # s^2 Hf y
            basis[0] = -h2
            basis[1] = -h1
            basis[2] = -zs0
            basis[3] = 1.0
            if plain:  # regmap = I: phi is the basis itself (the same numbers, 16 products fewer)
                for r in range(4):
                    phi[r] = basis[r]
            else:
                for r in range(p):
                    phi[r] = (regmap[r, 0] * basis[0] + regmap[r, 1] * basis[1]
                              + regmap[r, 2] * basis[2] + regmap[r, 3] * basis[3])  # fmt: skip
            out.eps[i] = step(th, st, phi, zu0, Ts, es.params)
        else:
            out.eps[i] = 0.0
        up_last = up
        for _ in range(n_sub):
            _substep(x, xn, o, up, s, pl, ps, forced)
    c["o_y"], c["o_v1"], c["o_v2"] = o[0], o[1], o[2]
    c["zy0"], c["zy1"], c["zs0"], c["zs1"], c["zu0"], c["zu1"] = zy0, zy1, zs0, zs1, zu0, zu1
    c["ym_prev"], c["u_prev"], c["up_last"] = ym_prev, u_prev, up_last
    return i1
