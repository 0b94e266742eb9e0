"""The robot description: the frozen parameters of one hexarot (Table 2 plus the assumed masses).

A `Robot` is never modified by an algorithm; every function of the package reads it together with
per-run arrays. Its array fields are read-only, so a frozen dataclass really is immutable.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from ._lazy import lazy_property
from .errors import InvalidParameter

__all__ = ["Robot"]

_SCALARS = (
    "a_u", "a_l", "s_1", "s_2", "m_p", "m_u", "J_m", "m_l", "b", "tau_max", "g",
    "coulomb", "coulomb_velocity", "actuator_time_constant",
)  # fmt: skip

ADDED_FIELDS = {"coulomb": 0.0, "coulomb_velocity": 0.05, "actuator_time_constant": 0.0}
"""Fields added after robots were first stored, with their defaults: at those values they stay out
of `to_dict` (and so of the digest and the TOML file), so a robot that does not use them keeps the
digest it always had."""


def _readonly(values, shape, field) -> np.ndarray:
    try:
        array = np.array(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidParameter(field, f"must be numbers, got {values!r}") from exc
    if array.shape != shape:
        raise InvalidParameter(field, f"must have shape {shape}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InvalidParameter(field, "must be finite")
    array.flags.writeable = False
    return array


@dataclasses.dataclass(frozen=True, eq=False)
class Robot:
    """Parameters of an axisymmetric hexarot (6-RUS), SI units.

    Geometry (Table 2): `a_u` arm length [m], `a_l` lower link length [m], `h` (6,) heights of
    the arms' planes of rotation [m], `s_1` circumradius of the platform triangle [m], `s_2`
    spacing of the two joints of one vertex pair [m].
    Mass properties (assumed; the paper gives none): `m_p` platform mass [kg],
    `platform_inertia` (3, 3) about the platform centroid in {P} [kg·m²], `m_u` arm mass [kg]
    (a slender rod from the axis to the universal joint), `J_m` rotor inertia [kg·m²], `m_l`
    lower link mass [kg] (a slender rod, no inertia about its own axis).
    Actuators: `b` viscous friction [N·m·s/rad], `tau_max` torque limit [N·m] (`inf`: none),
    `coulomb` Coulomb friction τ_c [N·m] with its smoothing velocity `coulomb_velocity` v
    [rad/s] (the friction is b ψ' + τ_c tanh(ψ'/v); `sim.Scenario` checks v against RK4's
    limit at its sample time, `sim.actuator.coulomb_velocity_min`), `actuator_time_constant`
    T [s] of a first-order lag on the commanded torque before the limit (0: none).
    `g` gravitational acceleration [m/s²], acting along -z of {W}.
    """

    a_u: float = 0.63
    a_l: float = 0.728
    h: Any = (1.39, 1.287, 1.335, 0.848, 0.742, 0.303)
    s_1: float = 0.774
    s_2: float = 0.06
    m_p: float = 100.0
    platform_inertia: Any = ((15.0, 0.0, 0.0), (0.0, 15.0, 0.0), (0.0, 0.0, 30.0))
    m_u: float = 10.0
    J_m: float = 0.5
    m_l: float = 5.0
    b: float = 0.0
    tau_max: float = 2000.0
    g: float = 9.81
    coulomb: float = ADDED_FIELDS["coulomb"]
    coulomb_velocity: float = ADDED_FIELDS["coulomb_velocity"]
    actuator_time_constant: float = ADDED_FIELDS["actuator_time_constant"]

    def __post_init__(self):
        for name in _SCALARS:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
                raise InvalidParameter(name, f"must be a number, got {value!r}")
            value = float(value)
            if math.isnan(value) or (math.isinf(value) and name != "tau_max"):
                raise InvalidParameter(name, "must be finite")
            object.__setattr__(self, name, value)
        for name in ("a_u", "a_l", "s_1", "s_2", "m_p", "m_u", "m_l", "tau_max", "coulomb_velocity"):
            if getattr(self, name) <= 0.0:
                raise InvalidParameter(name, f"must be positive, got {getattr(self, name)}")
        for name in ("J_m", "b", "g", "coulomb", "actuator_time_constant"):
            if getattr(self, name) < 0.0:
                raise InvalidParameter(name, f"must be non-negative, got {getattr(self, name)}")
        if self.s_2 >= self.s_1 * math.sqrt(3.0):
            raise InvalidParameter("s_2", f"must be smaller than the triangle's edge {self.s_1 * math.sqrt(3):.4g} m")
        h = _readonly(self.h, (6,), "h")
        if np.any(h <= 0.0):
            raise InvalidParameter("h", "all six heights must be positive")
        object.__setattr__(self, "h", h)
        try:
            inertia = np.asarray(self.platform_inertia, dtype=float)
        except (TypeError, ValueError) as exc:  # ragged rows, or not numbers
            raise InvalidParameter(
                "platform_inertia", f"must be a 3×3 matrix or its 3 diagonal values, got {self.platform_inertia!r}"
            ) from exc
        if inertia.shape == (3,):
            inertia = np.diag(inertia)
        inertia = _readonly(inertia, (3, 3), "platform_inertia")
        if not np.allclose(inertia, inertia.T, rtol=0.0, atol=1e-12 * max(1.0, np.abs(inertia).max())):
            raise InvalidParameter("platform_inertia", "must be symmetric")
        eigenvalues = np.linalg.eigvalsh(inertia)
        if eigenvalues.min() <= 0.0:
            raise InvalidParameter("platform_inertia", "must be positive definite")
        e = np.sort(eigenvalues)
        if e[0] + e[1] < e[2] * (1.0 - 1e-12):
            raise InvalidParameter("platform_inertia", "violates the triangle inequality of principal moments")
        object.__setattr__(self, "platform_inertia", inertia)

    @classmethod
    def default(cls) -> Robot:
        """Table 2's geometry with the assumed masses, b = 0, τ_max = 2000 N·m (docs/model.md, "What is modelled")."""
        return cls()

    # ----------------------------------------------------------------- derived, constant quantities
    @lazy_property
    def platform_joints(self) -> np.ndarray:
        """(6, 3) positions of the spherical joints in {P} [m], legs 1…6 in order.

        Vertex k = 0, 1, 2 sits at φ_k = 90° + 120° k; legs 1-3 end at the "minus" joint
        c_k - (s_2/2) t_k, legs 4-6 at the "plus" joint c_k + (s_2/2) t_k.
        """
        phi = np.deg2rad(90.0 + 120.0 * np.arange(3))
        c = self.s_1 * np.stack([np.cos(phi), np.sin(phi), np.zeros(3)], axis=-1)
        t = np.stack([-np.sin(phi), np.cos(phi), np.zeros(3)], axis=-1)
        p = np.concatenate([c - 0.5 * self.s_2 * t, c + 0.5 * self.s_2 * t])
        p.flags.writeable = False
        return p

    @lazy_property
    def arm_inertia(self) -> float:
        """Inertia of arm and rotor about the actuator axis [kg·m²]: m_u a_u²/3 + J_m."""
        return self.m_u * self.a_u**2 / 3.0 + self.J_m

    # ----------------------------------------------------------------- I/O
    def replace(self, **changes) -> Robot:
        """A copy with the given fields changed (validated); unknown fields raise `InvalidParameter`."""
        return dataclasses.replace(self, **_checked_fields(changes))

    def to_dict(self) -> dict:
        """Plain-Python fields (lists for arrays), the form stored in TOML and JSON; the `ADDED_FIELDS`
        only where they differ from their defaults."""
        out = {}
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.name in ADDED_FIELDS and value == ADDED_FIELDS[field.name]:
                continue
            out[field.name] = value.tolist() if isinstance(value, np.ndarray) else value
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, base: Robot | None = None) -> Robot:
        """A robot from a mapping of fields; missing fields are taken from `base` (default robot)."""
        if not isinstance(data, Mapping):
            raise InvalidParameter("robot", f"must be a table of fields, got {type(data).__name__}")
        return (base or cls.default()).replace(**dict(data))

    @classmethod
    def load(cls, path: str | Path) -> Robot:
        """Read a robot from a TOML file (fields at the top level or under `[robot]`)."""
        with open(path, "rb") as f:
            try:
                data = tomllib.load(f)
            except tomllib.TOMLDecodeError as exc:
                raise InvalidParameter("robot", f"{path} is not valid TOML: {exc}") from exc
        return cls.from_dict(data.get("robot", data))

    def save(self, path: str | Path) -> None:
        """Write the robot as a TOML file that `Robot.load` reads back to an equal robot."""
        Path(path).write_text(tomli_w.dumps({"robot": self.to_dict()}))

    def digest(self) -> str:
        """SHA-256 of the canonical JSON of the fields: identifies the robot in stored results."""
        text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"), allow_nan=True)
        return hashlib.sha256(text.encode()).hexdigest()

    def __eq__(self, other):
        if not isinstance(other, Robot):
            return NotImplemented
        return self.to_dict() == other.to_dict()

    def __hash__(self):
        return hash(self.digest())


def _checked_fields(changes: Mapping[str, Any]) -> dict:
    names = {field.name for field in dataclasses.fields(Robot)}
    unknown = sorted(set(changes) - names)
    if unknown:
        raise InvalidParameter(unknown[0], f"unknown robot field; known fields are {', '.join(sorted(names))}")
    return dict(changes)
