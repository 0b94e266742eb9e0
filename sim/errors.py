"""Exceptions of the `sim` package: one root, each refining the built-in it specialises."""

from __future__ import annotations

__all__ = ["SimError", "InvalidParameter", "OutOfReach", "NotConverged"]


class SimError(ValueError):
    """The simulation was asked something it cannot do with the given input."""


class InvalidParameter(SimError):
    """A parameter is missing, unknown, of the wrong shape, or outside its allowed range.

    `field` names the parameter (a keyword, or a dotted path such as `gains.K_P`); `message` says
    what is wrong with it, without the field's name.
    """

    def __init__(self, field: str, message: str):
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}")


class OutOfReach(SimError):
    """A pose lies outside the workspace: at least one leg cannot reach its platform joint."""

    def __init__(self, legs, *, index=None, time=None, waypoint=None):
        """`legs`: the legs 1…6 that cannot reach; `index`, `time` [s]: of the first sample out of
        reach; `waypoint`: the number (1, 2, …) of the path's first waypoint out of reach, if it is one."""
        self.legs = tuple(int(leg) for leg in legs)
        self.index = index
        self.time = time
        self.waypoint = waypoint
        where = ""
        if time is not None:
            where = f" at t = {time:.6g} s"
        elif index is not None:
            where = f" at pose index {index}"
        what = "pose" if waypoint is None else f"waypoint {waypoint}"
        names = ", ".join(str(leg) for leg in self.legs)
        plural = "s" if len(self.legs) > 1 else ""
        super().__init__(f"{what} out of reach{where}: leg{plural} {names} cannot reach the platform joint")


class NotConverged(SimError):
    """An iterative solve (forward kinematics) did not converge."""
