"""Controller files: a :class:`ControllerDesign` to a ``muarc-model`` file and back.

A controller file (``kind = "controller"``, :mod:`muarc.io.model_files`) holds

- ``K``: the continuous controller, ``u = K (yd - y)``, error in metres;
- ``K_discrete``: the same at the sampling period (``dt = Ts``), optional;
- ``data.controller``: ``u_max`` (input limit, optional), the sign convention;
- ``data.feedforward``: the adaptive feedforward (:class:`~muarc.design.Feedforward`),
  optional;
- ``data.design``: the design summary (structure, rho, margins, histories) and
  ``data.weights``: the weight specifications used.

Hand-written controller files need only ``K`` (or ``K_discrete``), as a state
space or a transfer function.

Examples
--------
>>> import control as ct
>>> from muarc.io import ModelFile
>>> mf = ModelFile(kind="controller", name="P", systems={"K": ct.ss([], [], [], [[2.0]])})
>>> c = read_controller(mf, sample_rate_hz=1000.0)
>>> c.discrete.Ts, c.discrete.D, c.feedforward is None
(0.001, 2.0, True)
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import control as ct

from muarc.controllers.discrete import DiscreteLTI
from muarc.controllers.runtime import LoopRuntime
from muarc.design.errors import WeightSpecError
from muarc.design.feedforward import Feedforward, feedforward_from_dict
from muarc.io.errors import ModelFileError
from muarc.io.model_files import ModelFile

__all__ = ["CONVENTION", "LoadedController", "controller_model_file", "read_controller"]

#: sign convention of every muarc controller file
CONVENTION = "u = K (yd - y); error in m, u in the plant's input units"


@dataclass(frozen=True)
class LoadedController:
    """A controller read from a file.

    Attributes
    ----------
    continuous : control.StateSpace or None
        ``K`` (input ``yd - y`` in m).
    discrete : DiscreteLTI
        The sampled controller.
    feedforward : Feedforward or None
    u_max : float
        Input limit (``inf``: none).
    data : dict
        The file's ``data`` (design summary ...).
    name : str
    """

    continuous: ct.StateSpace | None
    discrete: DiscreteLTI
    feedforward: Feedforward | None
    u_max: float
    data: Mapping
    name: str

    def runtime(self, y0: float = 0.0, adaptive: bool | None = None) -> LoopRuntime:
        """The per-sample Python runtime (:class:`muarc.controllers.runtime.LoopRuntime`).

        Examples
        --------
        >>> from muarc.controllers import DiscreteLTI
        >>> c = LoadedController(None, DiscreteLTI([[0.5]], [1.0], [1.0], 2.0, 1e-3), None,
        ...                      float("inf"), {}, "K")
        >>> c.runtime().step(ym=1e-3, yd=0.0, vd=0.0, ad=0.0)
        -0.002
        """
        ff = self.feedforward
        return LoopRuntime(
            self.discrete, None if ff is None else ff.settings,
            adaptive=(ff is not None and ff.adaptive) if adaptive is None else adaptive,
            beta=0.0 if ff is None else ff.beta, u_max=self.u_max, y0=y0,
        )  # fmt: skip


def controller_model_file(
    design,
    *,
    feedforward: Feedforward | None = None,
    u_max: float = math.inf,
    weights: Mapping | None = None,
    name: str = "K",
    provenance: Mapping | None = None,
) -> ModelFile:
    """The controller file of a :class:`~muarc.design.ControllerDesign`.

    Examples
    --------
    >>> import control as ct
    >>> from muarc.design import DesignOptions, design_controller
    >>> s = ct.tf("s")
    >>> w = {"W1": ct.tf([0.5, 50.0], [1.0, 0.05]), "W2": ct.tf([1e-3, 1e-2], [1e-5, 1.0])}
    >>> d = design_controller(1 / (s * (0.5 * s + 2.0)), w, structure="mixsyn",
    ...     options=DesignOptions(rs_target=1.0, max_order=4, units="m", rho_iterations=1,
    ...                           n_omega=31, sample_rate_hz=1000.0))
    >>> mf = controller_model_file(d)
    >>> mf.kind, sorted(mf.systems), mf.data["design"]["structure"]
    ('controller', ['K', 'K_discrete'], 'mixsyn')
    """
    systems = {"K": design.K}
    desc = {"K": "continuous controller, " + CONVENTION}
    if design.K_discrete is not None:
        systems["K_discrete"] = design.K_discrete.to_statespace()
        desc["K_discrete"] = f"sampled controller (Ts = {design.K_discrete.Ts:g} s), {CONVENTION}"
    data = {
        "controller": {"convention": CONVENTION, "u_max": u_max},
        "design": design.summary(),
        "weights": dict(weights or {}),
    }
    if feedforward is not None:
        data["feedforward"] = feedforward.to_dict()
    return ModelFile(kind="controller", name=name, systems=systems,
                     units={"input": "m (yd - y)", "output": "u", "time": "s"}, data=data,
                     descriptions=desc, provenance=dict(provenance or {}))  # fmt: skip


def read_controller(
    mf: ModelFile, *, sample_rate_hz: float | None = None, method: str = "tustin"
) -> LoadedController:
    """Continuous and discrete controller, feedforward and limit of a controller file.

    ``K_discrete`` is used when present (and ``sample_rate_hz`` is None or equal to
    its rate); otherwise ``K`` is discretised at ``sample_rate_hz`` (default: the
    rate of the design summary).
    """
    if mf.kind != "controller":
        raise ModelFileError(f"{mf.path or 'model'}: expected a controller file, found a "
                             f"{mf.kind} file")  # fmt: skip
    src = mf.path or "controller file"
    K = mf.systems.get("K")
    if K is not None and K.isdtime(strict=True):
        raise ModelFileError(f"{src}: system 'K' must be continuous (dt = 0); put a sampled "
                             "controller under 'K_discrete'")  # fmt: skip
    for name, sys in (("K", K), ("K_discrete", mf.systems.get("K_discrete"))):
        if sys is not None and (sys.ninputs, sys.noutputs) != (1, 1):
            raise ModelFileError(f"{src}: {name} must be SISO, found {sys.noutputs}x{sys.ninputs}")
    Kd_sys = mf.systems.get("K_discrete")
    if K is None and Kd_sys is None:
        raise ModelFileError(f"{src}: a controller file needs 'K' or 'K_discrete'")
    data = dict(mf.data)
    design = data.get("design", {}) if isinstance(data.get("design"), Mapping) else {}
    fs = sample_rate_hz if sample_rate_hz is not None else design.get("sample_rate_hz")
    Kd = None
    if Kd_sys is not None and (fs is None or abs(float(fs) * float(Kd_sys.dt) - 1.0) < 1e-9):
        Kd = DiscreteLTI.from_discrete(Kd_sys, allow_unstable=True)
    elif K is not None:
        if fs is None:
            raise ModelFileError(f"{src}: no sampling rate: give --sample-rate (Hz)")
        Kd = DiscreteLTI.from_continuous(K, 1.0 / float(fs), method=method, allow_unstable=True)
    else:
        raise ModelFileError(f"{src}: K_discrete has Ts = {Kd_sys.dt} s, not 1/{fs} Hz, and "
                             "there is no continuous K to resample")  # fmt: skip
    ctl = data.get("controller", {}) if isinstance(data.get("controller"), Mapping) else {}
    u_max = ctl.get("u_max", math.inf)
    try:
        u_max = math.inf if u_max in (None, "inf") else float(u_max)
    except (TypeError, ValueError):
        raise ModelFileError(
            f"{src}: controller.u_max must be a number, found {u_max!r}"
        ) from None
    ff = None
    if isinstance(data.get("feedforward"), Mapping):
        try:
            ff = feedforward_from_dict(data["feedforward"])
        except (WeightSpecError, ValueError) as exc:
            raise ModelFileError(f"{src}: feedforward: {exc}") from None
    return LoadedController(continuous=K, discrete=Kd, feedforward=ff, u_max=u_max, data=data,
                            name=mf.name)  # fmt: skip
