"""The contract of a controller: `Controller`, its declaration, and `Sample`, what its law is written on.

A controller is one module of `sim.controllers` holding one `Controller` (`CONTROLLER`), listed in
`sim.controllers.registry`. The declaration is all there is to know of it: its name, its gains in
their canonical order with their units, its default search box per form, its state, the per-sample
inputs it reads from the scenario (its tracks), whether it is one of the paper's four, the gains
that scale its feedback command, and its law, written once. Everything else is derived from it:
`sim.names`' lists, the job spec's default boxes, the numpy engine's controllers
(`sim.controllers.batch`), the compiled kernel's code (`sim.engines.compiled.templates.control`)
and the linear state-space form (`sim.controllers.linear`).

The law. `law(s)` computes sample k of every joint at once from `s`, a `Sample`, and returns
`(command, state)`: the command u(k) per joint [N·m], before the actuator's lag and the clip to
±τ_max, and the new value of each of the controller's states by name (every state, each a value
per joint). It is written with `+ - * /` on the sample's values and Python floats, and with the
sample's operations (`first`, `clip`, `fuzzy`, `times`, `let`) only, and it reads `s.form` only
to choose between its forms: so one function runs on (N, 6) arrays (the numpy engine), on symbols
(the kernel generator writes it out as the kernel's code for the controller) and on affine maps
(the linear form). Its order of operations is the order both engines compute in: the engines agree
to rounding, and a law kept unchanged keeps its results bit for bit.

This module and the controllers' modules are pure Python (no numpy): `sim.names` reads the
declarations, and the command line reads `sim.names`.
"""

from __future__ import annotations

import keyword

__all__ = ["Controller", "Sample", "Track", "JOINTS"]

JOINTS = 6
"""The joints a law acts on: every per-joint value has one entry per joint."""


class Track:
    """A per-sample input of a controller, computed from the scenario before the loop (the reference and
    the controller's model of the robot; `sim.controllers.tracks` computes it): `shape` (6,), a value
    per joint, or (6, 6), a matrix over the joints; `meaning`, what it is with its unit."""

    # a plain class, not a NamedTuple: the command line's start-up reads the declarations
    __slots__ = ("shape", "meaning")

    def __init__(self, shape: tuple[int, ...], meaning: str):
        if shape not in ((JOINTS,), (JOINTS, JOINTS)):
            raise ValueError(f"a track is (6,) per joint or (6, 6) over the joints, got {shape}")
        self.shape, self.meaning = shape, meaning

    def __repr__(self) -> str:
        return f"Track({self.shape!r}, {self.meaning!r})"


class Sample:
    """What a law sees at sample k (each backend fills these in), and the operations it may use.

    e: the measured error e(k) = ψ_ref(k) - m(k) per joint [rad].
    u_prev: the torque applied over the previous step per joint, after the lag and the clip [N·m]
        (0 at k = 0).
    dt: the sample time T_s [s].
    gains: name -> the gain per joint [SI].
    state: name -> the state's value before this sample, per joint (0 at k = 0).
    track: name -> the track's value at sample k (`Track`: per joint, or a matrix over the joints).
    form: the controller's form, one of its `forms` ("" for a controller with one form).
    """

    __slots__ = ("e", "u_prev", "dt", "gains", "state", "track", "form")

    def first(self, at_start, later):
        """`at_start` at k = 0, `later` after (e(-1) = e(0): no derivative kick at the first sample)."""
        raise NotImplementedError

    def clip(self, value, limit: float):
        """`value` clipped to [-limit, limit] per joint; NaN stays NaN. limit: a positive float."""
        raise NotImplementedError

    def fuzzy(self, E, DE):
        """DU of Table 5's rules (`sim.fuzzy.infer`) per joint, from E and DE in [-1, 1]."""
        raise NotImplementedError

    def times(self, matrix, vector):
        """matrix · vector over the joints (a (6, 6) track times a value per joint), summed left to right."""
        raise NotImplementedError

    def let(self, name: str, value):
        """`value`, named: the kernel computes it once into a local per joint. name: an identifier."""
        raise NotImplementedError


class Controller:
    """A controller's declaration (see the module's docstring).

    name: its name in `sim.names.CONTROLLERS`; title: how a table or a plot names it.
    gains: name -> meaning and SI unit, in the canonical order (the order of a tuning job's
        variables and of the kernel's gain rows).
    states: name -> meaning of each state per joint, each 0 at k = 0.
    law: `law(s: Sample) -> (command, state)`.
    boxes: form -> the default search box, gain -> (lo, hi) log10 of the SI gain, for each of
        `forms` (for a controller with one form, the key is "").
    loop_gains: the gains that scale its feedback command: multiplying them by one factor scales
        the command's feedback part by it (a common loop-gain factor).
    tracks: name -> `Track`, the per-sample inputs its law reads (none: a pure feedback law).
    forms: its forms, the first the default (empty: one form); a scenario's `fic_form` picks the FIC's.
    paper: whether it is one of the four controllers the paper compares (`report` iterates over those).
    """

    __slots__ = ("name", "title", "gains", "states", "law", "boxes", "loop_gains", "tracks", "forms", "paper")

    def __init__(
        self,
        *,
        name: str,
        title: str,
        gains: dict[str, str],
        states: dict[str, str],
        law,
        boxes: dict[str, dict[str, tuple[float, float]]],
        loop_gains: tuple[str, ...],
        tracks: dict[str, Track] | None = None,
        forms: tuple[str, ...] = (),
        paper: bool = False,
    ):
        self.name, self.title, self.law, self.paper = name, title, law, paper
        self.gains, self.states = dict(gains), dict(states)
        self.tracks = dict(tracks or {})
        self.forms, self.loop_gains = tuple(forms), tuple(loop_gains)
        self.boxes = {form: self._in_gain_order(form, box) for form, box in boxes.items()}
        self._check()

    @property
    def gain_names(self) -> tuple[str, ...]:
        """Its gains in their canonical order."""
        return tuple(self.gains)

    def box(self, form: str = "") -> dict[str, tuple[float, float]]:
        """The default search box of `form` ("" or the first form for the default): gain -> (lo, hi) log10."""
        return dict(self.boxes[form or (self.forms[0] if self.forms else "")])

    def _in_gain_order(self, form: str, box: dict[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
        if set(box) != set(self.gains):
            raise ValueError(
                f"{self.name}: the default box of form {form!r} names {sorted(box)}, its gains are {tuple(self.gains)}"
            )
        return {name: (float(box[name][0]), float(box[name][1])) for name in self.gains}

    def _check(self) -> None:
        names = (*self.gains, *self.states)
        for name in names:
            if not name.isidentifier() or keyword.iskeyword(name):
                raise ValueError(f"{self.name}: {name!r} is not an identifier")
        if len(set(names)) != len(names):
            raise ValueError(f"{self.name}: a gain and a state share a name")
        if set(self.boxes) != (set(self.forms) or {""}):
            raise ValueError(
                f"{self.name}: default boxes for {sorted(self.boxes)}, its forms are {self.forms or ('',)}"
            )
        for form, box in self.boxes.items():
            if not all(lo < hi for lo, hi in box.values()):
                raise ValueError(f"{self.name}: a default box of form {form!r} has lo >= hi")
        if not set(self.loop_gains) <= set(self.gains) or not self.loop_gains:
            raise ValueError(f"{self.name}: its loop gains {self.loop_gains} must be some of its gains")
        for name, track in self.tracks.items():
            if not isinstance(track, Track) or not name.isidentifier():
                raise ValueError(f"{self.name}: track {name!r} must be an identifier naming a Track")

    def __repr__(self) -> str:
        return f"Controller({self.name!r})"
