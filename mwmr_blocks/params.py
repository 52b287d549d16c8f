"""Parameter sets of the paper as frozen, validated dataclasses.

Every field carries, in its metadata, the SI unit, the paper symbol, the equation or table it
comes from, a one-line description and its allowed range.  Construction validates every field
and raises :class:`ValueError` naming the class, the field, the bad value and the allowed range.
Variants are made with :func:`dataclasses.replace`, which validates again.

Values are the paper's (Wang et al. 2021, Table 1 and Section 5) or, where the paper is wrong,
silent or ambiguous, the project's *adopted reading* of ``shared/spec/PAPER.md``; those fields say
``adopted`` in their description.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields
from typing import Any

from .qp import BACKENDS
from .registry import CONTROL_LAWS

INF = math.inf
#: A state bound at or beyond this magnitude is no bound (OSQP's own infinity, OSQP_INFTY): the MPC's x_min and
#: x_max default to it, finite, so that no FMU variable starts at +-INF (hosts report an infinite value read with
#: fmi2GetReal as an error: OMSimulator); the MPC takes such a bound as infinite (mwmr_blocks.mpc).
UNBOUNDED = 1e30

#: Torque limit of each wheel motor, N m.  Adopted: the axes of Figs. 8, 11 and 13.
TAU_MAX_DEFAULT = 50.0

#: Threshold of the disturbance-estimation convergence time of Table 2, rad/s^2 (adopted; the paper
#: gives none).
CONVERGENCE_THRESHOLD = 0.05


def param(default: Any, *, unit: str, symbol: str, eq: str, doc: str, lo: float | None = None,
          hi: float | None = None, lo_open: bool = False, hi_open: bool = False, length: int | None = None,
          choices: tuple[str, ...] | None = None, allow_inf: bool = False, integer: bool = False):
    """A dataclass field with the metadata used for documentation and validation (every keyword argument)."""
    meta = {"unit": unit, "symbol": symbol, "eq": eq, "doc": doc, "lo": lo, "hi": hi, "lo_open": lo_open,
            "hi_open": hi_open, "length": length, "choices": choices, "allow_inf": allow_inf, "integer": integer}
    return field(default=default, metadata=meta)


def range_text(meta: dict) -> str:
    """The allowed values of a field with metadata ``meta``, in words (used by the checks' messages)."""
    if meta["choices"] is not None:
        return "one of " + ", ".join(repr(c) for c in meta["choices"])
    lo = -INF if meta["lo"] is None else meta["lo"]
    hi = INF if meta["hi"] is None else meta["hi"]
    left = "(" if (meta["lo_open"] or lo == -INF) else "["
    right = ")" if (meta["hi_open"] or hi == INF) else "]"
    kind = "an integer" if meta["integer"] else "a number"
    return f"{kind} in {left}{lo:g}, {hi:g}{right}"


class ParameterError(ValueError):
    """A parameter value out of its allowed range; ``field`` names the dataclass field and ``index`` the
    element of a vector field (None for a scalar or the vector as a whole)."""

    def __init__(self, message: str, field: str, value: Any, index: int | None = None):
        super().__init__(message)
        self.field = field
        self.value = value
        self.index = index


class Params:
    """Base of every parameter set: validates each field from its metadata on construction."""

    def __post_init__(self) -> None:
        for f in fields(self):
            meta = f.metadata
            if not meta:
                continue
            value = getattr(self, f.name)
            if meta["length"] is not None:
                self._check_vector(f.name, value, meta)
            else:
                object.__setattr__(self, f.name, self._check_scalar(f.name, value, meta))
        self._check()

    # -- hooks -----------------------------------------------------------------------------------
    def _check(self) -> None:
        """Cross-field checks; subclasses override and call :meth:`_fail`."""

    # -- helpers ---------------------------------------------------------------------------------
    def _fail(self, name: str, value: Any, allowed: str) -> None:
        base, _, rest = name.partition("[")
        index = int(rest.rstrip("]")) if rest else None
        meta = {f.name: f.metadata for f in fields(self)}.get(base, {})
        unit = f" [{meta['unit']}]" if meta.get("unit") else ""
        raise ParameterError(
            f"{type(self).__name__}.{name} = {value!r}{unit} is invalid: must be {allowed}", base, value, index
        )

    def _check_scalar(self, name: str, value: Any, meta: dict) -> Any:
        if meta["choices"] is not None:
            if not isinstance(value, str) or value not in meta["choices"]:
                self._fail(name, value, range_text(meta))
            return value
        if isinstance(value, bool) and not meta["integer"]:
            # booleans are flags (no range); keep them as they are
            if meta["lo"] is None and meta["hi"] is None:
                return value
        try:
            number = float(value)
        except (TypeError, ValueError):
            self._fail(name, value, range_text(meta))
        if math.isnan(number) or (math.isinf(number) and not meta["allow_inf"]):
            self._fail(name, value, range_text(meta))
        if meta["integer"]:
            if number != int(number):
                self._fail(name, value, range_text(meta))
            number = int(number)
        lo, hi = meta["lo"], meta["hi"]
        if lo is not None and (number < lo or (meta["lo_open"] and number == lo)):
            self._fail(name, value, range_text(meta))
        if hi is not None and (number > hi or (meta["hi_open"] and number == hi)):
            self._fail(name, value, range_text(meta))
        return number

    def _check_vector(self, name: str, value: Any, meta: dict) -> None:
        try:
            items = tuple(value)
        except TypeError:
            self._fail(name, value, f"a sequence of {meta['length']} values, each {range_text(meta)}")
        if len(items) != meta["length"]:
            self._fail(name, value, f"a sequence of {meta['length']} values, each {range_text(meta)}")
        checked = tuple(self._check_scalar(f"{name}[{i}]", v, meta) for i, v in enumerate(items))
        object.__setattr__(self, name, checked)

    @classmethod
    def describe(cls) -> list[dict]:
        """Metadata of every field (name, default, unit, symbol, equation, description, range)."""
        rows = []
        for f in fields(cls):
            if not f.metadata:  # a nested parameter set: described by its own class
                continue
            rows.append(
                dict(
                    name=f.name,
                    default=f.default,
                    unit=f.metadata["unit"],
                    symbol=f.metadata["symbol"],
                    eq=f.metadata["eq"],
                    doc=f.metadata["doc"],
                    range=range_text(f.metadata),
                )
            )
        return rows

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RobotParams(Params):
    """Mecanum robot, Table 1 and Eqs. (1)-(11), (29)-(30).  Used both as the plant's *true*
    parameters and as the controllers' *nominal* ones."""

    m: float = param(300.0, unit="kg", symbol="m", eq="Table 1", doc="robot mass", lo=0, lo_open=True)
    Iz: float = param(200.0, unit="kg.m2", symbol="I_z", eq="Table 1", doc="yaw inertia of the robot", lo=0, lo_open=True)
    Iw: float = param(5.0, unit="kg.m2", symbol="I_w", eq="Table 1", doc="wheel inertia", lo=0, lo_open=True)
    R: float = param(0.05, unit="m", symbol="R", eq="Table 1", doc="wheel radius", lo=0, lo_open=True)
    L: float = param(0.8, unit="m", symbol="L", eq="Table 1", doc="longitudinal wheel distance to centre", lo=0, lo_open=True)
    l: float = param(0.5, unit="m", symbol="l", eq="Table 1", doc="lateral wheel distance to centre", lo=0, lo_open=True)
    lam: float = param(0.5, unit="N.m.s/rad", symbol="lambda_i", eq="(9)", doc="viscous friction per wheel (H_n = diag(lambda))", lo=0)
    tau_max: float = param(TAU_MAX_DEFAULT, unit="N.m", symbol="tau_max", eq="(30)",
                           doc="torque saturation, sat clips to [-tau_max, tau_max] (adopted: Figs. 8, 11, 13)",
                           lo=0, lo_open=True)


@dataclass(frozen=True)
class DisturbanceParams(Params):
    """Total disturbance f_dis(t) of Eq. (29), rad/s^2 per wheel.

    ``paper``: ``amplitude * [-sin(omega t), sin(omega t), -cos(omega t), cos(omega t)]`` (Section 5);
    ``none``: zero; ``sinusoid``: ``amplitudes_i sin(omega t + phases_i) + offsets_i``.
    """

    kind: str = param("paper", unit="", symbol="", eq="Section 5", doc="disturbance profile", choices=("paper", "none", "sinusoid"))
    amplitude: float = param(1.0, unit="rad/s2", symbol="", eq="Section 5", doc="scale of the paper profile", lo=0)
    omega: float = param(0.2, unit="rad/s", symbol="", eq="Section 5", doc="angular frequency of the profile", lo=0)
    amplitudes: tuple = param((1.0, 1.0, 1.0, 1.0), unit="rad/s2", symbol="", eq="", doc="per-wheel amplitudes (sinusoid)", length=4)
    phases: tuple = param((0.0, 0.0, 0.0, 0.0), unit="rad", symbol="", eq="", doc="per-wheel phases (sinusoid)", length=4)
    offsets: tuple = param((0.0, 0.0, 0.0, 0.0), unit="rad/s2", symbol="", eq="", doc="per-wheel constant offsets (sinusoid)", length=4)


@dataclass(frozen=True)
class PlantParams(Params):
    """One robot as simulated: integrator of Eqs. (4) and (29) and its initial state."""

    method: str = param("rk4", unit="", symbol="", eq="", doc="fixed-step integrator", choices=("euler", "rk4"))
    substeps: int = param(1, unit="", symbol="", eq="", doc="integrator sub-steps per call", lo=1, hi=100000, integer=True)
    x0: float = param(-0.2, unit="m", symbol="x_f(0)", eq="Section 5", doc="initial x position")
    y0: float = param(0.0, unit="m", symbol="y_f(0)", eq="Section 5", doc="initial y position")
    theta0: float = param(0.0, unit="rad", symbol="theta_f(0)", eq="Section 5", doc="initial heading")
    w0: tuple = param((0.25, 1.5, 1.5, 0.25), unit="rad/s", symbol="q_dot(0)", eq="Section 5",
                      doc="initial wheel speeds (adopted: the leader's w_l(0) from (47))", length=4)


@dataclass(frozen=True)
class LeaderParams(Params):
    """Leader reference.  ``paper``: wheel speeds (47) ``w1 = w4 = a - b cos(omega_ref t)``,
    ``w2 = w3 = a + b cos(omega_ref t)``; ``body-velocity``: ``v(t) = v0 + v_amp cos(v_omega t + v_phase)``
    per component (vx, vy, omega_z).  The pose integrates Eq. (4)."""

    kind: str = param("paper", unit="", symbol="", eq="(47)", doc="reference kind", choices=("paper", "body-velocity"))
    a: float = param(0.875, unit="rad/s", symbol="", eq="(47)", doc="mean wheel speed of (47)")
    b: float = param(0.625, unit="rad/s", symbol="", eq="(47)", doc="wheel speed amplitude of (47)")
    omega_ref: float = param(0.1, unit="rad/s", symbol="", eq="(47)", doc="angular frequency of (47)", lo=0)
    v0: tuple = param((0.0, 0.0, 0.0), unit="m/s, m/s, rad/s", symbol="v_l", eq="(1)", doc="constant body velocity", length=3)
    v_amp: tuple = param((0.0, 0.0, 0.0), unit="m/s, m/s, rad/s", symbol="", eq="", doc="body velocity amplitude", length=3)
    v_omega: float = param(0.0, unit="rad/s", symbol="", eq="", doc="body velocity angular frequency", lo=0)
    v_phase: tuple = param((0.0, 0.0, 0.0), unit="rad", symbol="", eq="", doc="body velocity phases", length=3)
    method: str = param("rk4", unit="", symbol="", eq="", doc="pose integrator", choices=("euler", "rk4"))
    substeps: int = param(1, unit="", symbol="", eq="", doc="integrator sub-steps per call", lo=1, hi=100000, integer=True)
    x0: float = param(0.0, unit="m", symbol="x_l(0)", eq="Section 5", doc="initial x position")
    y0: float = param(0.0, unit="m", symbol="y_l(0)", eq="Section 5", doc="initial y position")
    theta0: float = param(0.0, unit="rad", symbol="theta_l(0)", eq="Section 5", doc="initial heading")


@dataclass(frozen=True)
class MPCParams(Params):
    """Formation MPC, Eqs. (18)-(24) and the QP back ends (25)-(28)."""

    Ts: float = param(0.1, unit="s", symbol="T_s", eq="Table 1, (18)", doc="MPC sampling period", lo=0, lo_open=True)
    Np: int = param(3, unit="", symbol="N_p", eq="(23)", doc="prediction horizon", lo=1, hi=200, integer=True)
    q: float = param(1200.0, unit="", symbol="Q", eq="(23)", doc="state weight, Q = q I", lo=0, lo_open=True)
    p: float = param(200.0, unit="", symbol="P", eq="(23)", doc="increment weight, P = p I", lo=0, lo_open=True)
    u_max: tuple = param((0.16, 0.16, 0.16), unit="m/s, m/s, rad/s", symbol="u_max", eq="(20)",
                         doc="|u_j| bound (adopted: Figs. 5-6)", length=3, lo=0, lo_open=True, allow_inf=True)
    du_max: tuple = param((0.02, 0.02, 0.02), unit="m/s, m/s, rad/s", symbol="du_max", eq="(20)",
                          doc="|du_j| bound per step (adopted: Figs. 5-6)", length=3, lo=0, lo_open=True, allow_inf=True)
    x_min: tuple = param((-UNBOUNDED, -UNBOUNDED, -UNBOUNDED), unit="m, m, rad", symbol="x_min", eq="(20)",
                         doc="lower state bound; at or below -1e30: none (adopted: unbounded)", length=3,
                         allow_inf=True)
    x_max: tuple = param((UNBOUNDED, UNBOUNDED, UNBOUNDED), unit="m, m, rad", symbol="x_max", eq="(20)",
                         doc="upper state bound; at or above 1e30: none (adopted: unbounded)", length=3,
                         allow_inf=True)
    offset: tuple = param((0.0, 0.2, 0.0), unit="m, m, rad", symbol="x_d", eq="(23)",
                          doc="desired formation offset (lx_d, ly_d, theta_e_d) (adopted: (0, 0.2, 0))", length=3)
    qp: str = param("osqp", unit="", symbol="", eq="(24)",
                    doc="QP back end (the registry mwmr_blocks.qp.BACKENDS; daqp and cvxpy: optional packages)",
                    choices=tuple(BACKENDS))
    wd_dot: str = param("backward", unit="", symbol="w_d_dot", eq="(42)",
                        doc="desired wheel acceleration: backward difference over Ts, or zero (adopted)",
                        choices=("backward", "zero"))
    wd_dot_first: str = param("backward", unit="", symbol="w_d_dot(0)", eq="(18), (42); PAPER.md section 3",
                              doc="w_d_dot at the first sample: backward difference from w_d(-1) = J+ (v_l(t0) + u(-1)), "
                                  "u(-1) = 0 as the increment model (18) implies (adopted), or zero",
                              choices=("backward", "zero"))
    eps_abs: float = param(1e-10, unit="", symbol="", eq="", doc="OSQP absolute tolerance", lo=0, lo_open=True)
    eps_rel: float = param(1e-10, unit="", symbol="", eq="", doc="OSQP relative tolerance", lo=0)
    max_iter: int = param(20000, unit="", symbol="", eq="", doc="OSQP iteration limit", lo=1, integer=True)
    rho: float = param(0.1, unit="", symbol="", eq="", doc="OSQP initial ADMM step, reset before every solve", lo=0, lo_open=True)
    dnn_step: float = param(0.4, unit="", symbol="", eq="(28)",
                            doc="Euler step of the network in fictitious time (adopted; below 0.5)", lo=0, lo_open=True, hi=0.5, hi_open=True)
    dnn_delay: int = param(1, unit="", symbol="epsilon", eq="(28)",
                           doc="delay epsilon in Euler steps of the network (adopted)", lo=0, hi=1000, integer=True)
    dnn_tol: float = param(1e-11, unit="", symbol="", eq="(25)", doc="stop when |mu - P(mu - D(G mu + p))|_inf is below this (adopted)", lo=0, lo_open=True)
    dnn_max_iter: int = param(200000, unit="", symbol="", eq="(28)", doc="network iteration limit", lo=1, integer=True)
    dnn_kappa_max: float = param(1e8, unit="", symbol="kappa_max", eq="(26)", doc="upper bound of the multipliers (adopted)", lo=0, lo_open=True)

    def _check(self) -> None:
        for i, (lo, hi) in enumerate(zip(self.x_min, self.x_max)):
            if not lo < hi:
                self._fail("x_min", self.x_min, f"below x_max = {self.x_max} in every component (component {i})")


@dataclass(frozen=True)
class ESOParams(Params):
    """Extended state observer, Eqs. (31)-(33); K_z1 = kz1 I, K_z2 = kz2 I.

    Adopted: the paper prints -20 and -150, which make (33) unstable; the magnitudes are used."""

    kz1: float = param(20.0, unit="1/s", symbol="K_z1", eq="(32)", doc="observer gain on the speed error (adopted sign)", lo=0, lo_open=True)
    kz2: float = param(150.0, unit="1/s2", symbol="K_z2", eq="(32)", doc="observer gain of the disturbance estimate (adopted sign)", lo=0, lo_open=True)


@dataclass(frozen=True)
class ESOASMCParams(Params):
    """ESO-based adaptive sliding mode control, Eqs. (37)-(42)."""

    K1: float = param(2.0, unit="1/s", symbol="K_1", eq="(38)", doc="sliding surface gain, K_1 = k I", lo=0, lo_open=True)
    upsilon: float = param(0.2, unit="", symbol="Upsilon_i", eq="(40)", doc="adaptation rate of k_2i", lo=0)
    zeta: float = param(0.1, unit="", symbol="zeta_i", eq="(40)", doc="adaptation rate of k_3i", lo=0)
    chi: float = param(0.01, unit="rad/s", symbol="chi", eq="(39)", doc="boundary-layer thickness (adopted)", lo=0, lo_open=True)
    k2_0: float = param(0.1, unit="rad/s2", symbol="k_2i(0)", eq="(40)", doc="initial switching gain (adopted)", lo=0)
    k3_0: float = param(1.0, unit="1/s", symbol="k_3i(0)", eq="(40)", doc="initial linear gain (adopted)", lo=0)


@dataclass(frozen=True)
class SMCParams(Params):
    """Conventional sliding mode control, Eq. (45)."""

    K1: float = param(2.0, unit="1/s", symbol="K_1", eq="(45)", doc="sliding surface gain", lo=0, lo_open=True)
    K2: float = param(0.1, unit="rad/s2", symbol="K_2", eq="(45)", doc="switching gain", lo=0)
    K3: float = param(1.0, unit="1/s", symbol="K_3", eq="(45)", doc="linear reaching gain", lo=0)


@dataclass(frozen=True)
class RATSMCParams(Params):
    """Robust adaptive terminal sliding mode control, Eq. (46)."""

    K2: float = param(0.1, unit="", symbol="K_2c", eq="(46)", doc="terminal reaching gain", lo=0)
    K3: float = param(5.0, unit="1/s", symbol="K_3c", eq="(46)", doc="linear reaching gain", lo=0)
    c1: float = param(0.01, unit="", symbol="c_1", eq="(46)", doc="gain of sig^sigma1(e1)", lo=0)
    c2: float = param(0.01, unit="", symbol="c_2", eq="(46)", doc="gain of sig^sigma2(e1)", lo=0)
    sigma1: float = param(2.0, unit="", symbol="sigma_1", eq="(46)", doc="exponent sigma_1", lo=0, lo_open=True)
    sigma2: float = param(0.6, unit="", symbol="sigma_2", eq="(46)", doc="exponent sigma_2", lo=0, lo_open=True)
    nu: float = param(0.5, unit="", symbol="nu", eq="(46)", doc="exponent of |s|", lo=0, lo_open=True)
    varsigma1: float = param(-25.0, unit="", symbol="varsigma_1", eq="(46)", doc="adaptation rate f_hat_dot = varsigma_1 s", hi=0)


@dataclass(frozen=True)
class ControllerParams(Params):
    """The wheel controller of one robot: which law, its gains, the ESO and the nominal robot."""

    controller: str = param("eso-asmc", unit="", symbol="", eq="Section 4-5", doc="control law", choices=CONTROL_LAWS)

    eso: ESOParams = field(default_factory=ESOParams)
    asmc: ESOASMCParams = field(default_factory=ESOASMCParams)
    smc: SMCParams = field(default_factory=SMCParams)
    ratsmc: RATSMCParams = field(default_factory=RATSMCParams)
    robot: RobotParams = field(default_factory=RobotParams)
    w_hat0: tuple = param((0.25, 1.5, 1.5, 0.25), unit="rad/s", symbol="w_hat(0)", eq="(32)",
                          doc="initial ESO speed estimate (adopted: w(0))", length=4)
    max_substep: float = param(0.1, unit="s", symbol="", eq="(32)",
                               doc="longest forward-Euler step of the observer and the laws' integrals: a "
                                   "communication step is cut into equal sub-steps no longer than this (adopted: "
                                   "0.1 s, the longest step of the paper's scenarios, whose Euler run reproduces "
                                   "Table 2; Euler on the ESO (33) is unstable above about 0.134 s with Kz1 = 20, "
                                   "Kz2 = 150: ESO-ASMC refuses a max_substep at or above that limit, computed from "
                                   "the gains and the nominal robot, ESO.euler_limit)", lo=0, lo_open=True)
