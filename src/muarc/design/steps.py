"""The steps of :func:`muarc.design.design_controller` after the rho search.

Reduction with the step-down of rho (:func:`_reduce`), and the verification of the
chosen controller: closed loops on every model, discretisation, loop margins
(:func:`_verify`).  :class:`_Problem` holds what every step works on.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property

import control as ct
import numpy as np

from muarc.controllers.discrete import DiscreteLTI
from muarc.design.checks import (
    channel_peaks,
    closed_loop_stable,
    robust_report_safe,
    sampled_check,
)
from muarc.design.errors import DesignFailedError
from muarc.design.options import DesignOptions
from muarc.design.plants import controller_to_metres, generalized_plant
from muarc.robust.dk.musyn import musyn
from muarc.robust.dk.rs_target import RsTrial
from muarc.robust.errors import ReductionError, RobustError
from muarc.robust.genplant import ss_arrays
from muarc.robust.hinf.hinfsyn import hinfsyn
from muarc.robust.reduction import reduce_controller

__all__ = ["ReductionTrial"]


@dataclass(frozen=True)
class ReductionTrial:
    """One reduction attempt (one rho, one method), its margin re-checked on the full plant."""

    rho: float
    method: str
    order: int
    full_order: int
    rs_margin: float
    stable: bool
    accepted: bool
    note: str = ""


def _trial_info(tr: RsTrial) -> dict:
    return {
        "rho": tr.rho,
        "rs_margin": tr.rs_margin,
        "mu_np": tr.mu_np,
        "feasible": tr.feasible,
        "order": tr.controller_order,
        "time_s": tr.time,
    }


def _hinf_trial(
    builder, rho: float, omega: np.ndarray, rs_target: float, builder_syn=None
) -> tuple:
    t0 = time.perf_counter()
    gp = builder(rho)
    syn = (builder_syn or builder)(rho)
    a, b, c, d = ss_arrays(syn.sys)
    try:
        k = hinfsyn(ct.ss(a, b[:, syn.n_unc_in :], c, d[:, syn.n_unc_in :]), 1, 1).K
    except RobustError as exc:  # this rho fails (e.g. a numerical assumption check): infeasible
        nan = math.nan
        tr = RsTrial(rho, nan, nan, nan, nan, False, 0, 0, time.perf_counter() - t0)
        return None, tr, str(exc)
    rep = robust_report_safe(gp, k, omega=omega, lower=False)  # the search's fast path
    tr = RsTrial(
        rho=rho,
        mu_rs=rep.mu_rs,
        mu_np=rep.mu_np,
        mu_rp=rep.mu_rp,
        rs_margin=rep.rs_margin,
        feasible=bool(rep.feasible(rs_target) and rep.mu_np <= 1.0),
        controller_order=int(k.nstates),
        dk_iterations=0,
        time=time.perf_counter() - t0,
    )
    return k, tr, ""


def _reduce_and_check(gp, K, rho, opt: DesignOptions, omega, hist, say, accept, np_max):
    """Full controller if small enough, else ``opt.reduction_methods`` in turn (re-checked).

    ``accept(K) -> str`` is the check on the other models ("" when it passes).
    """
    n = int(K.nstates)
    rep_full = robust_report_safe(gp, K, omega=omega)
    ok_full = (
        n <= opt.max_order
        and rep_full.stable
        and rep_full.rs_margin >= opt.rs_target
        and rep_full.mu_np <= np_max
    )
    note = accept(K) if ok_full else ""
    hist.append(
        ReductionTrial(
            rho, "full", n, n, rep_full.rs_margin, rep_full.stable, ok_full and not note, note
        )
    )
    if ok_full and not note:
        return K, rep_full, "none"
    # default: closed-loop weighted (Enns) truncation first, it keeps the loop where it is
    # sensitive; on the twin's data, plain balanced truncation at the same rho kept the RS margin
    # but lost stability with the large-motion friction (mode damping) the weights do not cover
    for method in opt.reduction_methods:
        try:
            red = reduce_controller(K, min(opt.max_order, n), P=gp, method=method)
        except ReductionError as exc:
            hist.append(
                ReductionTrial(rho, method, opt.max_order, n, math.nan, False, False, str(exc))
            )
            continue
        if not red.stable:
            hist.append(
                ReductionTrial(
                    rho, method, red.order, n, math.nan, False, False, "closed loop unstable"
                )
            )
            say("reduction", {"rho": rho, "method": method, "stable": False})
            continue
        rep = robust_report_safe(gp, red.K, omega=omega)
        ok = bool(rep.stable and rep.rs_margin >= opt.rs_target and rep.mu_np <= np_max)
        note = accept(red.K) if ok else ""
        ok = ok and not note
        hist.append(ReductionTrial(rho, method, red.order, n, rep.rs_margin, rep.stable, ok, note))
        say(
            "reduction",
            {
                "rho": rho,
                "method": method,
                "stable": rep.stable,
                "rs_margin": rep.rs_margin,
                "order": red.order,
                "note": note,
            },
        )
        if ok:
            return red.K, rep, method
    return None


@dataclass(frozen=True)
class _Problem:
    """What every step of :func:`design_controller` works on: models, weights, options, grid."""

    G: ct.LTI
    weights: Mapping[str, ct.LTI]
    structure: str
    full: ct.LTI | None
    variants: Mapping[str, ct.LTI]
    opt: DesignOptions
    omega: np.ndarray
    sampled_plant: ct.StateSpace | None
    G_syn: ct.LTI

    @property
    def checked(self) -> ct.LTI:
        """The model of the sampled-loop check: the full model when given."""
        return self.full if self.full is not None else self.G

    # rho only scales the performance outputs: the interconnection is built once per model
    @cached_property
    def _base(self):
        return generalized_plant(self.structure, self.G, self.weights, self.opt.units)

    @cached_property
    def _syn_base(self):
        return generalized_plant(self.structure, self.G_syn, self.weights, self.opt.units)

    def plant(self, rho: float):
        """The generalised plant at ``rho`` (every check is on it)."""
        return self._base.scale_performance(rho) if rho != 1.0 else self._base

    def syn_plant(self, rho: float):
        """The plant the synthesis runs on (``G`` with its j-axis poles shifted for mixsyn)."""
        return self._syn_base.scale_performance(rho) if rho != 1.0 else self._syn_base

    def discretise(self, K_m: ct.StateSpace) -> DiscreteLTI:
        opt = self.opt
        return DiscreteLTI.from_continuous(
            K_m,
            1.0 / opt.sample_rate_hz,
            method=opt.method,
            prewarp=opt.prewarp,
            allow_unstable=True,
        )

    def accept(self, K_design: ct.StateSpace) -> str:
        """Why ``K_design`` fails on the checked models ('' when its loops are all stable)."""
        K_m = controller_to_metres(K_design, self.opt.units)
        checks = {"nominal": self.G, **({} if self.full is None else {"full": self.full})}
        checks.update(self.variants)
        bad = [name for name, sys in checks.items() if not closed_loop_stable(sys, K_m)[0]]
        if not bad and self.opt.sample_rate_hz is not None:
            if not sampled_check(self.checked, self.discretise(K_m), self.sampled_plant)[0]:
                bad = [f"the sampled {'full' if self.full is not None else 'nominal'} model"]
        return f"closed loop unstable on {', '.join(bad)}" if bad else ""


def _step_down_trial(p: _Problem, gp, rho: float, dk_results: dict) -> tuple:
    """A controller at a rho the search did not design (``gp``: its plant); ``(K, RsTrial)``."""
    opt = p.opt
    if p.structure != "fig3":
        K, tr, _ = _hinf_trial(p.plant, rho, p.omega, opt.rs_target, p.syn_plant)
        return K, tr
    res = dk_results[rho] = musyn(
        gp, omega=p.omega, max_iter=opt.dk_iterations, d_order=opt.d_order
    )
    rep = robust_report_safe(gp, res.K, omega=p.omega)
    tr = RsTrial(
        rho,
        rep.mu_rs,
        rep.mu_np,
        rep.mu_rp,
        rep.rs_margin,
        bool(rep.stable and rep.rs_margin >= opt.rs_target),
        int(res.K.nstates),
        len(res.history),
        0.0,
    )
    return res.K, tr


def _reduce(p: _Problem, rho0: float, K0, rho_history: list, dk_results: dict, say) -> tuple:
    """Step 2: a reduced controller meeting the target, at rho0 or the next rho tried.

    Tried in turn: ``rho0``, the other feasible rhos of the search (largest first),
    then up to ``max_step_downs`` rhos, each ``rho_step`` times the smallest tried.
    Returns ``(chosen, reduction trials, status, notes)``; ``chosen`` is ``(rho,
    K_full, K_reduced, report, method)`` or None when no trial met the target.
    """
    opt = p.opt
    np_max = 1.0 if p.structure == "mixsyn" else math.inf
    red_hist: list[ReductionTrial] = []
    feas = sorted({t.rho for t in rho_history if t.feasible}, reverse=True)
    queue: list[tuple[float, ct.StateSpace | None]] = [(rho0, K0)]
    queue += [(r, None) for r in feas if r != rho0]
    n_steps = 0
    while queue or n_steps < opt.max_step_downs:
        if queue:
            rho, K = queue.pop(0)
        else:
            n_steps += 1
            rho, K = min(t.rho for t in rho_history) * opt.rho_step, None
        gp = p.plant(rho)
        if K is None:
            K, tr = _step_down_trial(p, gp, rho, dk_results)
            if rho not in {t.rho for t in rho_history}:
                rho_history.append(tr)
                say("step_down", _trial_info(tr))
            if not tr.feasible:
                continue
        got = _reduce_and_check(gp, K, rho, opt, p.omega, red_hist, say, p.accept, np_max)
        if got is not None:
            if rho == rho0:
                return (rho, K, *got), red_hist, "ok", []
            note = f"reduced controller at rho = {rho0:g} missed the target; used rho = {rho:g}"
            return (rho, K, *got), red_hist, "ok_rho_stepped_down", [note]
    return None, red_hist, "ok", []


def _no_controller(opt: DesignOptions, red_hist: list[ReductionTrial]) -> DesignFailedError:
    tried = "; ".join(
        f"rho {t.rho:.4g} {t.method}: margin {t.rs_margin:.4g}"
        + (f" ({t.note})" if t.note else "")
        for t in red_hist
    )
    return DesignFailedError(
        f"no controller of order <= {opt.max_order} with RS margin >= {opt.rs_target} "
        f"(and a stable loop on every model) found; trials: {tried}"
    )


@dataclass(frozen=True)
class _Verified:
    """Step 3: the chosen controller in metres, discretised, and its loops checked."""

    K_m: ct.StateSpace
    K_discrete: DiscreteLTI | None
    stable_nominal: bool
    stable_full: bool | None
    stable_sampled: bool | None
    stable_variants: dict[str, bool]
    loop: dict
    notes: tuple[str, ...]

    @property
    def all_stable(self) -> bool:
        return bool(
            self.stable_nominal
            and self.stable_full is not False
            and self.stable_sampled is not False
            and all(self.stable_variants.values())
        )


def _verify(p: _Problem, K_red: ct.StateSpace, rho: float) -> _Verified:
    """Steps 3 and 4: closed loops on every model, discretisation, loop margins."""
    opt, G, full = p.opt, p.G, p.full
    notes = []
    K_m = controller_to_metres(K_red, opt.units)
    ok_nom, mre = closed_loop_stable(G, K_m)
    ok_full = None if full is None else closed_loop_stable(full, K_m)[0]
    if not ok_nom:
        notes.append(f"closed loop on the nominal model UNSTABLE (max Re {mre:.3g})")
    if ok_full is False:
        notes.append("closed loop on the full model UNSTABLE")
    ok_var = {k: closed_loop_stable(v, K_m)[0] for k, v in p.variants.items()}
    notes += [f"closed loop on {k} UNSTABLE" for k, ok in ok_var.items() if not ok]
    Kd, ok_s = None, None
    if opt.sample_rate_hz is not None:
        Kd = p.discretise(K_m)
        ok_s, radius = sampled_check(p.checked, Kd, p.sampled_plant)
        if not ok_s:
            notes.append(
                f"sampled closed loop at {opt.sample_rate_hz:g} Hz UNSTABLE "
                f"(spectral radius {radius:.6g})"
            )
    loop: dict = {}
    if ok_nom:
        from muarc.design.margins import loop_summary

        Gd = p.sampled_plant
        if Gd is None and Kd is not None:
            Gd = ct.c2d(ct.ss(p.checked), Kd.Ts, method="zoh")
        loop = loop_summary(G, K_m, None if Kd is None else Kd.to_statespace(), Gd)
    if p.structure == "mixsyn" and rho < 1.0:
        notes.append(_mixsyn_rho_note(p, K_red, rho))
    return _Verified(K_m, Kd, ok_nom, ok_full, ok_s, ok_var, loop, tuple(notes))


def _mixsyn_rho_note(p: _Problem, K_red: ct.StateSpace, rho: float) -> str:
    """Which weight keeps rho below 1 (the weights as given are not met)."""
    pk = channel_peaks(p.G, p.weights, K_red, p.opt.units, rho, p.omega)
    worst = max(("W1 S", "W2 KS"), key=lambda n: pk[n])
    return (
        f"the weights are met at rho = {rho:.3g} < 1 (W1's |S| bound at {rho:.3g} times its "
        f"bandwidth): limited by {'W1 (performance)' if worst == 'W1 S' else 'W2 (effort)'}"
        f", peaks |rho W1 S| {pk['W1 S']:.3g}, |rho W2 KS| {pk['W2 KS']:.3g}"
        + (f", |W3 T| {pk['W3 T']:.3g}" if "W3 T" in pk else "")
    )
