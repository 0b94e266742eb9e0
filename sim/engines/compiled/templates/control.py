"""The kernel's code for the controllers, written from their laws (`sim.controllers`): one branch per
controller code of `_sample`, which reads the code's states, computes `command0` … `command5` (the
command before the lag and the clip) and writes the new states.

Each branch is its controller's `law` called on symbols (`_Symbols`, a `Sample` whose values are
`Joints`, six expressions each): the law the numpy engine runs on arrays, written out in the same
order of operations, as `sim.cost`'s terms are. The states are read into locals before the law and
written after it, so a new state never feeds another's update within a sample.
"""

from __future__ import annotations

from ....controllers.base import JOINTS, Controller, Sample
from ....controllers.registry import REGISTRY
from .layout import CONTROLLER_CODES, Expr, Source, operand, track, w

# locals of `_sample` a law's `let` must not take (the state's locals are `state_<name><i>`)
_TAKEN = {"e", "m", "psi", "prev", "d", "je", "jd", "pe", "command", "tau"}


class Joints:
    """Six expressions, one per joint: a per-joint value of a law, written out. `+ - * /` act joint by
    joint with another `Joints`, an `Expr` or a number; `joints[i]` is joint i's expression."""

    __slots__ = ("items",)

    def __init__(self, items):
        self.items = tuple(items)
        if len(self.items) != JOINTS:
            raise ValueError(f"a per-joint value has {JOINTS} expressions, got {len(self.items)}")

    def _each(self, other, combine):
        if isinstance(other, Joints):
            return Joints(combine(a, b) for a, b in zip(self.items, other.items, strict=True))
        other = operand(other)
        if other is None:
            return NotImplemented
        return Joints(combine(a, other) for a in self.items)

    def __add__(self, other):
        return self._each(other, lambda a, b: a + b)

    def __radd__(self, other):
        return self._each(other, lambda a, b: b + a)

    def __sub__(self, other):
        return self._each(other, lambda a, b: a - b)

    def __rsub__(self, other):
        return self._each(other, lambda a, b: b - a)

    def __mul__(self, other):
        return self._each(other, lambda a, b: a * b)

    def __rmul__(self, other):
        return self._each(other, lambda a, b: b * a)

    def __truediv__(self, other):
        return self._each(other, lambda a, b: a / b)

    def __rtruediv__(self, other):
        return self._each(other, lambda a, b: b / a)

    def __getitem__(self, i: int) -> Expr:
        return self.items[i]


def _per_joint(text) -> Joints:
    return Joints(Expr(text(i)) for i in range(JOINTS))


class _Symbols(Sample):
    """A law's sample k in `_sample`'s terms: e{i}, the TAU, G and C rows of the lane, dt, its tracks."""

    __slots__ = ("src",)

    def __init__(self, src: Source, definition: Controller, form: str):
        self.src = src
        self.e = _per_joint(lambda i: f"e{i}")
        self.u_prev = _per_joint(lambda i: w("TAU", i))  # TAU still holds the previous step's torque here
        self.dt = Expr("dt")
        self.gains = {name: _per_joint(lambda i, r=r: w(f"G{r}", i)) for r, name in enumerate(definition.gains)}
        self.state = {name: _per_joint(lambda i, name=name: f"state_{name}{i}") for name in definition.states}
        self.track = {}
        for name, declared in definition.tracks.items():
            row = f"{definition.name}_{name}".upper()  # its first row (layout.CONTROLLER_TRACKS)
            if len(declared.shape) == 1:
                self.track[name] = _per_joint(lambda i, row=row: track(row, i))
            else:  # a matrix over the joints: its row r is track row r
                self.track[name] = tuple(
                    _per_joint(lambda c, row=row, r=r: track(row, c, row=r)) for r in range(JOINTS)
                )
        self.form = form

    def first(self, at_start, later):
        return Joints(Expr(f"({a} if k == 0 else {b})") for a, b in zip(at_start.items, later.items, strict=True))

    def clip(self, value, limit):
        return Joints(Expr(f"_clip({v}, {float(limit)!r})") for v in value.items)

    def fuzzy(self, E, DE):
        return Joints(Expr(f"_fuzzy({a}, {b}, table)") for a, b in zip(E.items, DE.items, strict=True))

    def times(self, matrix, vector):
        rows = []
        for row in matrix:
            total = row[0] * vector[0]
            for c in range(1, JOINTS):
                total = total + row[c] * vector[c]
            rows.append(total)
        return Joints(rows)

    def let(self, name, value):
        if not name.isidentifier() or name in _TAKEN or name.startswith("state_"):
            raise ValueError(f"a law's value may not be named {name!r} in the kernel")
        for i in range(JOINTS):
            self.src(f"{name}{i} = {value[i]}")
        return _per_joint(lambda i: f"{name}{i}")


def emit_control(src: Source) -> None:
    """An if/elif chain on the lane's controller code: each code's law, from e{i} to command{i} and its new
    states. The engine passes only codes of `CONTROLLER_CODES`."""
    for index, (code, name, form) in enumerate(CONTROLLER_CODES):
        definition = REGISTRY[name]
        src(f"{'if' if index == 0 else 'elif'} controller == {code}:")
        src.indent()
        for r, state in enumerate(definition.states):
            for i in range(JOINTS):
                src(f"state_{state}{i} = {w(f'C{r}', i)}")
        command, new_state = definition.law(_Symbols(src, definition, form))
        for i in range(JOINTS):
            src(f"command{i} = {command[i]}")
        if set(new_state) != set(definition.states):
            raise AssertionError(f"{name}'s law returned the states {sorted(new_state)}")
        for r, state in enumerate(definition.states):
            for i in range(JOINTS):
                src(f"{w(f'C{r}', i)} = {new_state[state][i]}")
        src.dedent()
