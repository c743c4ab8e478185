"""The result of :func:`muarc.ident.identify_from_data` (a frozen record of every fitted piece)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import control as ct
import numpy as np

from muarc.ident.modal import ModalModel
from muarc.ident.quality import FitQuality
from muarc.ident.ratfit import RationalFit
from muarc.ident.select import StructureChoice
from muarc.ident.stagefit import StageModel
from muarc.ident.timedomain import RigidBodyEstimate
from muarc.ident.uncertainty import UncertaintyWeight
from muarc.ident.vectfit import VectorFit
from muarc.io.frf import FRFData
from muarc.io.model_files import ModelFile, provenance

__all__ = ["DataIdentification"]


@dataclass(frozen=True)
class DataIdentification:
    """Result of :func:`identify_from_data`.

    Attributes
    ----------
    frf : FRFData
        The data used (with the variances actually used as weights).
    variance_estimated : bool
        Whether those variances were estimated from the data (no ``var`` given).
    structure : {"stage", "modal", "rational"}
    nominal : control.StateSpace
        Design model (stage: ``G1 G2``; modal: the modal model with its delay as a
        Pade approximant of order ``pade_order``; rational: the fit).
    full : control.StateSpace
        Nominal times the high-frequency factor (stage), else the nominal.
    high : control.TransferFunction or None
        The high-frequency factor G3 (stage fit with ``high_orders``).
    stage : StageModel or None
    rational : RationalFit or None
    weight : UncertaintyWeight or None
        Multiplicative cover of the data about the nominal model on the fit band.
    band : (float, float)
        Fit band (rad/s).
    split : float or None
        Split frequency of the stage fit (rad/s).
    resonances : tuple of float
        Resonances seen in the data (rad/s), when the split was chosen from them.
    fit_percent : float
        Weighted NRMSE fit (%) of the full model on the band.
    band_errors : dict
        ``(lo, hi) -> (max dB error, max phase error deg)``.
    rigid : RigidBodyEstimate or None
        Time-domain least squares (eq. 1), when a record was given.
    beta : float or None
        Arctan sharpness used there (s/m).
    beta_estimated : bool
    notes : tuple of str
    timings : dict
    status : str
        ``"ok"`` or ``"poor"`` (a band's error well above the noise, see ``quality``).
    modal : ModalModel or None
        The modal model (structures ``auto``/``modal``/``rigid``/``suspended``).
    choice : StructureChoice or None
        The scored candidates and why the structure was chosen.
    pade_order : int
        Order of the Pade approximant of the delay in ``nominal`` (0: no delay).
    quality : FitQuality or None
        Per-band error (dB, deg) of the full model against the data.
    vector : VectorFit or None
        The vector fit (structure ``"rational"`` without given orders).
    """

    frf: FRFData
    variance_estimated: bool
    structure: str
    nominal: ct.StateSpace
    full: ct.StateSpace
    high: ct.TransferFunction | None
    stage: StageModel | None
    rational: RationalFit | None
    weight: UncertaintyWeight | None
    band: tuple[float, float]
    split: float | None
    resonances: tuple[float, ...]
    fit_percent: float
    band_errors: dict
    rigid: RigidBodyEstimate | None
    beta: float | None
    beta_estimated: bool
    notes: tuple[str, ...] = ()
    timings: dict = field(default_factory=dict)
    status: str = "ok"
    modal: ModalModel | None = None
    choice: StructureChoice | None = None
    pade_order: int = 0
    quality: FitQuality | None = None
    vector: VectorFit | None = None

    def response(self, omega: np.ndarray) -> np.ndarray:
        """Full-model response at ``omega`` (rad/s), from the well-conditioned factors."""
        s = 1j * np.asarray(omega, float)
        if self.modal is not None:
            return self.modal.response(omega)
        if self.vector is not None:
            return self.vector.response(omega)
        if self.stage is not None:
            return self.stage.response(omega)
        return self.rational(s)

    def nominal_response(self, omega: np.ndarray) -> np.ndarray:
        """Nominal-model response at ``omega`` (rad/s); the delay as its Pade approximant."""
        s = 1j * np.asarray(omega, float)
        if self.modal is not None:
            g = self.modal.response(omega, delay=False)
            if self.pade_order:
                num, den = ct.pade(self.modal.delay, self.pade_order)
                g = g * np.polyval(num, s) / np.polyval(den, s)
            return g
        if self.vector is not None:
            return self.vector.response(omega)
        if self.stage is not None:
            return self.stage.low(s)
        return self.rational(s)

    def plant_summary(self) -> dict:
        """The physical reading a design starts from, the same keys for every structure.

        ``kind`` ("free", "suspended" or "rational"), ``mass_kg``,
        ``damping_n_s_per_m``, ``stiffness_n_per_m`` (0 if free), ``modes`` (``f_hz``,
        ``zeta``, ``collocated``, ``f_ar_hz`` the nearest anti-resonance, ``rhp_zero``),
        ``first_mode_hz`` (NaN without modes), ``lag_pole_rad_s`` (NaN without),
        ``delay_s``, ``pade_order`` (of the delay in ``nominal``), ``band_hz`` and
        ``status`` ("ok"/"poor").
        """
        two_pi = 2.0 * np.pi
        out: dict = {
            "band_hz": [self.band[0] / two_pi, self.band[1] / two_pi],
            "status": self.status,
            "delay_s": 0.0,
            "pade_order": self.pade_order,
            "lag_pole_rad_s": float("nan"),
            "modes": [],
        }
        if self.modal is not None:
            md = self.modal
            out.update(
                kind="suspended" if md.stiffness > 0 else "free",
                mass_kg=md.mass,
                damping_n_s_per_m=md.damping,
                stiffness_n_per_m=md.stiffness,
                lag_pole_rad_s=md.lag_pole,
                delay_s=md.delay,
            )
            out["modes"] = [
                {
                    "f_hz": m.f_hz,
                    "zeta": m.zeta,
                    "collocated": m.collocated,
                    "f_ar_hz": m.omega_ar / two_pi,
                    "rhp_zero": m.rhp_zero,
                }
                for m in md.modes
            ]
        elif self.stage is not None:
            st = self.stage
            out.update(
                kind="free",
                mass_kg=st.M_fd,
                damping_n_s_per_m=st.B_fd,
                stiffness_n_per_m=0.0,
                lag_pole_rad_s=st.lag_pole,
            )
            out["modes"] = [
                {
                    "f_hz": m.omega_r / two_pi,
                    "zeta": m.zeta_r,
                    "collocated": bool(m.omega_ar < m.omega_r),
                    "f_ar_hz": m.omega_ar / two_pi,
                    "rhp_zero": False,
                }
                for m in st.modes
            ]
        else:
            out["kind"] = "rational"
        out["first_mode_hz"] = out["modes"][0]["f_hz"] if out["modes"] else float("nan")
        return out

    def model_systems(self) -> tuple[dict[str, ct.StateSpace], dict[str, str]]:
        """The systems of the plant model file, and a description of each.

        ``nominal`` always; ``nominal_no_delay`` (modal structures), ``full`` (with a
        high-frequency factor), ``high`` (that factor, DC gain 1), ``wunc`` (the
        uncertainty weight) and ``variant_large_motion`` (a stage fit with a
        time-domain estimate) when the identification has them.
        """
        from muarc.controllers.realization import cascade_realization, zpk_realization

        systems = {"nominal": self.nominal}
        desc = {
            "nominal": {
                "rational": "design model (u -> position in m)",
                "stage": "rigid body + flexible mode(s) + lag: G1 G2 (u -> position in m)",
            }.get(
                self.structure, "modal model, delay as its Pade approximant (u -> position in m)"
            )
        }
        if self.modal is not None:
            systems["nominal_no_delay"] = self.modal.system()
            desc["nominal_no_delay"] = "modal model without the input delay (delay_s in data)"
        if self.full is not self.nominal:
            systems["full"] = self.full
            desc["full"] = "nominal times the high-frequency factor: G1 G2 G3"
        if self.high is not None:
            hf = self.stage.high
            systems["high"] = zpk_realization(hf.zeros, hf.poles, hf.gain)
            desc["high"] = "high-frequency factor G3 (DC gain 1)"
        if self.weight is not None:
            systems["wunc"] = cascade_realization(self.weight.tf)
            desc["wunc"] = "data-driven multiplicative uncertainty weight about 'nominal'"
        if self.rigid is not None and self.stage is not None:
            st, r = self.stage, self.rigid
            s = ct.tf("s")
            # the same stage with the large-motion friction of the time-domain estimate (eq. 1):
            # G1 = 1/(s (M s + B)) with (M, B) of the LS instead of the small-signal FRF values
            corr = ct.ss((st.M_fd * s + st.B_fd) / (r.M * s + r.B))
            systems["variant_large_motion"] = ct.series(corr, self.full)
            desc["variant_large_motion"] = (
                "full model with the time-domain (large-motion) mass "
                "and damping in G1: the design must stabilise it too"
            )
        return systems, desc

    def model_file(self, name: str, inputs: Sequence[str] = ()) -> ModelFile:
        """The ``muarc-model`` plant file of this identification (:mod:`muarc.io.model_files`).

        Parameters
        ----------
        name : str
            Name of the plant (e.g. the data file's stem).
        inputs : sequence of str
            The data files, recorded with their SHA-256 in the provenance.

        Returns
        -------
        ModelFile
            :meth:`model_systems`, with :meth:`summary` (``identification``, and its
            ``time_domain`` part on its own) and :meth:`plant_summary` (``plant``) as data.

        Examples
        --------
        >>> import numpy as np, control as ct
        >>> from muarc.ident import identify_from_data
        >>> s = ct.tf("s")
        >>> w = np.geomspace(5.0, 2000.0, 200)
        >>> res = identify_from_data(ct.frd(1 / (0.5 * s**2 + 5 * s), w), structure="rational",
        ...                          orders=(0, 1), integrators=1, weight=False)
        >>> mf = res.model_file("stage")
        >>> mf.kind, sorted(mf.systems), mf.descriptions["nominal"]
        ('plant', ['nominal'], 'design model (u -> position in m)')
        """
        systems, desc = self.model_systems()
        data = {"identification": self.summary(), "plant": self.plant_summary()}
        if "time_domain" in data["identification"]:
            data["time_domain"] = data["identification"].pop("time_domain")
        return ModelFile(
            kind="plant",
            name=name,
            systems=systems,
            units={
                "input": "u (plant input units)",
                "output": "m",
                "time": "s",
                "frequency": "rad/s",
            },
            data=data,
            descriptions=desc,
            provenance=provenance(tuple(inputs)),
        )

    def summary(self) -> dict:
        """JSON-compatible summary of the fit (numbers in SI units, rad/s)."""
        out: dict = {
            "structure": self.structure,
            "band_rad_s": list(self.band),
            "fit_percent": self.fit_percent,
            "band_errors": [
                {"band_rad_s": [lo, hi], "max_db": e[0], "max_deg": e[1]}
                for (lo, hi), e in self.band_errors.items()
            ],
            "n_lines": int(self.frf.omega.size),
            "variance_estimated": self.variance_estimated,
            "nominal_order": int(self.nominal.nstates),
            "full_order": int(self.full.nstates),
            "notes": list(self.notes),
            "status": self.status,
        }
        if self.split is not None:
            out["split_rad_s"] = self.split
        if self.resonances:
            out["resonances_rad_s"] = list(self.resonances)
        out.update(self._physical_summary())
        out.update(self._selection_summary())
        out.update(self._extras_summary())
        return out

    def _physical_summary(self) -> dict:
        """The physical reading: the stage structure's or the modal model's keys."""
        out: dict = {}
        st = self.stage
        if st is not None:
            out["stage"] = {
                "M_fd": st.M_fd,
                "B_fd": st.B_fd,
                "lag_pole_rad_s": st.lag_pole,
                "modes": [
                    {
                        "omega_ar_rad_s": m.omega_ar,
                        "zeta_ar": m.zeta_ar,
                        "omega_r_rad_s": m.omega_r,
                        "zeta_r": m.zeta_r,
                    }
                    for m in st.modes
                ],
            }
        if self.modal is not None:
            md = self.modal.summary()
            md["pade_order"] = self.pade_order
            out["modal"] = md
            # the same physical reading in the keys of the paper's stage structure
            out["stage"] = {
                "M_fd": md["mass_kg"],
                "B_fd": md["damping_n_s_per_m"],
                "K": md["stiffness_n_per_m"],
                "lag_pole_rad_s": md["lag_pole_rad_s"],
                "delay_s": md["delay_s"],
                "modes": md["modes"],
            }
        return out

    def _selection_summary(self) -> dict:
        """How the structure was chosen, the per-band quality and the vector fit."""
        out: dict = {}
        if self.choice is not None:
            out["selection"] = {
                "chosen": self.choice.chosen.label,
                "reason": self.choice.reason,
                "candidates": [
                    {
                        "structure": c.label,
                        "n_params": c.n_params,
                        "heldout_error": c.heldout,
                        "train_error": c.train,
                    }
                    for c in self.choice.candidates
                ],
            }
        if self.quality is not None:
            out["quality"] = self.quality.summary()
        if self.vector is not None:
            vf = self.vector
            out["vector_fit"] = {
                "order": vf.order,
                "heldout_error": vf.heldout,
                "orders_tried": [list(o) for o in vf.orders],
            }
        return out

    def _extras_summary(self) -> dict:
        """The uncertainty weight and the time-domain least squares (eq. 1)."""
        out: dict = {}
        if self.weight is not None:
            out["weight"] = {
                "order": self.weight.order,
                "margin_db": self.weight.margin_db,
                "mean_excess_db": self.weight.mean_excess_db,
            }
        if self.rigid is not None:
            r = self.rigid
            out["time_domain"] = {
                "M": r.M,
                "B": r.B,
                "Af": r.Af,
                "Fdis": r.Fdis,
                "stderr": dict(r.stderr),
                "residual_rms": r.residual_rms,
                "condition": r.condition,
                "n_samples": r.n_samples,
                "beta_s_per_m": self.beta,
                "beta_estimated": self.beta_estimated,
            }
        return out
