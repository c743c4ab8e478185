"""Per-sample Python runtime of a loop controller: the reference for exported code.

:class:`LoopRuntime` executes, one call per sample, exactly the controller part
(steps 2-4) of the sampled-data loop described in :mod:`muarc.sim.loop`, the loop
that :func:`muarc.sim.simulate` compiles; there the loop is one fast kernel, here
each step is a few statements with the names of that description
(``DiscreteLTI`` feedback, feedforward ``-phi_d' theta_hat``, the limit with its
anti-windup excess, the ``Hf`` filters and the LS step of :func:`muarc.adaptive.ls_step`).
It is written for clarity first: the generated C code of :mod:`muarc.export` is
compared with it sample by sample, and :func:`muarc.sim.stepwise.run_closed_loop`
runs it on the twin.  Per sample it only avoids work that cannot change a number:
the ``Hf`` filter updates on two entries are written out in Python floats (the same
products and sums, in the same order, as numpy's elementwise operations), the matrix
products keep their BLAS calls, and the LS step calls its kernel
:func:`muarc.adaptive.projection_ls_step` on a workspace kept from step to step.

Examples
--------
>>> from muarc.controllers import DiscreteLTI
>>> fb = DiscreteLTI(A=[[0.5]], B=[1.0], C=[1.0], D=2.0, Ts=1e-3)
>>> rt = LoopRuntime(fb)
>>> rt.step(ym=1e-3, yd=0.0, vd=0.0, ad=0.0), rt.step(ym=1e-3, yd=0.0, vd=0.0, ad=0.0)
(-0.002, -0.003)
"""

from __future__ import annotations

import math

import numpy as np

from muarc.adaptive.estimator import EstimatorSettings, filter_matrices, projection_ls_step
from muarc.controllers.discrete import DiscreteLTI
from muarc.errors import MuarcInputError

__all__ = ["LoopRuntime"]


class LoopRuntime:
    """Stateful per-sample controller: feedback ``DiscreteLTI`` + optional (adaptive) ARC.

    Parameters
    ----------
    feedback : DiscreteLTI
        ``w = yd - y_m -> u_fb``.
    estimator : EstimatorSettings, optional
        Feedforward settings; None: no feedforward.
    adaptive : bool
        Adapt ``theta_hat`` (ARC) or hold ``theta0`` (static feedforward).
    beta : float
        Arctan sharpness of ``Sf`` (s/m), needed with a feedforward.
    u_max : float
        Input limit (``inf``: none).
    y0 : float
        Initial position (m) for the regressor filters (at rest).
    """

    def __init__(
        self,
        feedback: DiscreteLTI,
        estimator: EstimatorSettings | None = None,
        *,
        adaptive: bool = True,
        beta: float = 0.0,
        u_max: float = math.inf,
        y0: float = 0.0,
    ) -> None:
        if not isinstance(feedback, DiscreteLTI):
            raise MuarcInputError(f"feedback must be a DiscreteLTI, got {type(feedback).__name__}")
        if estimator is not None and not (math.isfinite(beta) and beta > 0):
            raise MuarcInputError(f"beta must be finite and > 0 with a feedforward, got {beta!r}")
        if not u_max > 0:
            raise MuarcInputError(f"u_max must be > 0, got {u_max!r}")
        self.feedback = feedback
        self.estimator = estimator
        self.adaptive = bool(adaptive) and estimator is not None
        self.beta = float(beta)
        self.u_max = float(u_max)
        self.Ts = feedback.Ts
        if estimator is not None:
            self._filt = filter_matrices(estimator.tau_f, self.Ts)
            f = self._filt
            # the two-entry filter inputs as Python floats (see _filter_step)
            self._g, self._ga, self._gb = (f[k].tolist() for k in ("G", "Ga", "Gb"))
            self._phid = np.ones(4)  # [-ad, -vd, -Sf(vd), 1]: entries 0-2 set per sample
            self._phi = np.ones(4)  # [-s^2 Hf y, -s Hf y, -Hf Sf(v_m), 1], the same
            self._zyy = np.empty(3)  # [z_y, y_m], the input of the filter outputs C
            p = estimator.n_params  # LS kernel state: Gamma over two rows of workspace
            self._ls_state = np.zeros((p + 2, p))
        self.reset(y0)

    def reset(self, y0: float = 0.0) -> None:
        """Zero controller state, ``theta_hat = theta0``, ``Gamma = Gamma0``, filters at ``y0``."""
        self.x = self.feedback.initial_state()
        est = self.estimator
        self.theta = np.zeros(4) if est is None else np.asarray(est.theta0, float).copy()
        self.gamma = np.zeros((4, 4)) if est is None else est.gamma_matrix
        self.zy = np.array([float(y0), 0.0])
        self.zs = np.zeros(2)
        self.zu = np.zeros(2)
        self.k = 0
        self.ym_prev = math.nan
        self.up_last = 0.0
        self.u_ff = self.u_fb = self.u_cmd = self.eps = 0.0

    def step(self, ym: float, yd: float, vd: float, ad: float) -> float:
        """One sample: measured and desired position (m), desired velocity and acceleration.

        Returns the applied (limited) input ``u``.
        """
        fb, Ts = self.feedback, self.Ts
        vm = 0.0 if self.k == 0 else (ym - self.ym_prev) / Ts
        ym_old, self.ym_prev = self.ym_prev, ym
        w = -(ym - yd)
        ufb = fb.output(self.x, w)
        uff = 0.0
        if self.estimator is not None:
            phid = self._phid
            phid[0], phid[1], phid[2] = -ad, -vd, -math.atan(self.beta * vd)
            uff = -float(phid.dot(self.theta))  # the ddot of ``phid @ theta``
        ucmd = uff + ufb
        u = min(max(ucmd, -self.u_max), self.u_max)
        self.x = fb.update(self.x, w, u - ucmd)
        if self.adaptive:
            if self.k > 0:  # filters over [t_k-1, t_k] (see adaptive.filter_matrices)
                self._filter_step(ym_old, ym, math.atan(self.beta * vm))
            self._ls_step(ym)
        self.up_last = u
        self.k += 1
        self.u_ff, self.u_fb, self.u_cmd = uff, ufb, ucmd
        return u

    def _filter_step(self, ym_old: float, ym: float, sf_vm: float) -> None:
        # z+ = Phi z + G w (+ Gb y_k for the FOH position input), filter_matrices.  Entry by
        # entry in Python floats, ``(Phi z)_i + G_i w`` rounds exactly as numpy's
        # ``Phi @ z + G * w`` (float64 products and sums, left to right); Phi z stays a BLAS
        # call (``dot`` and ``@`` make the same dgemv call).
        phi_mat = self._filt["Phi"]
        (g0, g1), (ga0, ga1), (gb0, gb1) = self._g, self._ga, self._gb
        yo, yn, up = float(ym_old), float(ym), float(self.up_last)
        a0, a1 = phi_mat.dot(self.zy).tolist()
        self.zy = np.array([(a0 + ga0 * yo) + gb0 * yn, (a1 + ga1 * yo) + gb1 * yn])
        a0, a1 = phi_mat.dot(self.zs).tolist()
        self.zs = np.array([a0 + g0 * sf_vm, a1 + g1 * sf_vm])
        a0, a1 = phi_mat.dot(self.zu).tolist()
        self.zu = np.array([a0 + g0 * up, a1 + g1 * up])

    def _ls_step(self, ym: float) -> None:
        # the regressor phi of eq. (8) from the filtered signals, then one LS step: what
        # adaptive.ls_step does, on a kept workspace (the kernel writes its two rows before
        # reading them) instead of fresh, validated copies; theta and Gamma are new arrays
        zyy, phi = self._zyy, self._phi
        zyy[0], zyy[1], zyy[2] = self.zy[0], self.zy[1], ym
        _, hy1, hy2 = self._filt["C"].dot(zyy).tolist()  # [Hf, s Hf, s^2 Hf] y
        phi[0], phi[1], phi[2] = -hy2, -hy1, -self.zs[0]
        theta = np.array(self.theta, dtype=float, order="C")
        state = self._ls_state
        p = state.shape[1]
        state[:p] = self.gamma
        eps = projection_ls_step(
            theta, state, phi, float(self.zu[0]), float(self.Ts), self.estimator.kernel_params
        )
        self.theta, self.gamma, self.eps = theta, state[:p].copy(), float(eps)
