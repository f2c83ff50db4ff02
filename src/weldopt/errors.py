"""One exception tree for weldopt.

Every error derives from :class:`WeldoptError` and carries the data needed to understand it
(the file and field, the waypoint or sample, the joint and its limit), so that a caller never
has to parse a message.
"""

from __future__ import annotations

from pathlib import Path

__all__ = [
    "WeldoptError",
    "InputError",
    "OptionError",
    "NotOPWError",
    "RobotFileError",
    "TaskFileError",
    "StudyFileError",
    "EulerSingularity",
    "Unreachable",
    "Infeasible",
    "SolverFailed",
    "LimitViolation",
    "OutputError",
]


class WeldoptError(Exception):
    """Base class of every error raised by weldopt.

    Every error pickles with its attributes (it crosses process boundaries in parallel runs),
    whatever its constructor's signature.

    Attributes:
        seam: The name of the seam the error was raised for (set by the stage chain,
            :func:`weldopt.planning.plan.plan_one_seam`), or ``None`` when it concerns no seam.
    """

    seam: str | None = None

    def __reduce__(self) -> tuple:
        return (_restore, (type(self), self.args, dict(self.__dict__)))


def _restore(cls: type, args: tuple, state: dict) -> WeldoptError:
    """Rebuild a pickled error without calling its ``__init__`` (whose signature may differ)."""
    err = cls.__new__(cls, *args)
    err.args = args
    err.__dict__.update(state)
    return err


class InputError(WeldoptError, ValueError):
    """An argument has the wrong shape, is not finite, or is otherwise invalid."""


class OptionError(InputError):
    """A stage option is outside its range (raised by the options dataclass itself).

    The task reader restates it as a :class:`TaskFileError` naming the file and the field
    (``[table].option``).

    Attributes:
        option: The option's name (``max_iter``), as its table spells it.
        reason: What is wrong with it.
    """

    def __init__(self, option: str, reason: str) -> None:
        self.option = option
        self.reason = reason
        super().__init__(f"{option}: {reason}")


class NotOPWError(InputError):
    """A robot's MDH table is not of the OPW class, so it has no closed-form IK.

    Attributes:
        joint: The offending joint (1-based), when one is to blame.
        parameter: The offending MDH parameter (``alpha``, ``d`` or ``r``), when known.
    """

    def __init__(self, message: str, *, joint: int | None = None, parameter: str | None = None):
        self.joint = joint
        self.parameter = parameter
        prefix = (
            ""
            if message.startswith("closed-form IK")
            else "closed-form IK does not handle this table: "
        )
        super().__init__(prefix + message)


class _FileFieldError(WeldoptError, ValueError):
    """An error in a file, naming the file and the offending field."""

    kind = "file"

    def __init__(self, path: str | Path | None, field: str | None, message: str) -> None:
        self.path = None if path is None else str(path)
        self.field = field
        self.reason = message
        where = self.path if self.path is not None else f"<{self.kind}>"
        if field:
            where = f"{where}: field '{field}'"
        super().__init__(f"{where}: {message}")


class RobotFileError(_FileFieldError):
    """A robot description (TOML file or rows given in Python) is malformed.

    Attributes:
        path: The file, or ``None`` for a robot built in Python.
        field: The dotted name of the offending field, e.g. ``joint[3].velocity``.
        reason: What is wrong with it.
    """

    kind = "robot"


class TaskFileError(_FileFieldError):
    """A task file is malformed (unknown key, wrong shape, non-finite value, ...).

    Attributes:
        path: The task file, or ``None`` for a task built in Python.
        field: The dotted name of the offending field, e.g. ``seam.points[2]``.
        reason: What is wrong with it.
    """

    kind = "task"


class StudyFileError(_FileFieldError):
    """A study file (``weldopt study``) is malformed: a bad sweep key, range or objective.

    Attributes:
        path: The study file.
        field: The dotted name of the offending field, e.g. ``sweep[1].key``.
        reason: What is wrong with it.
    """

    kind = "study"


class EulerSingularity(WeldoptError, ValueError):
    """Euler ZYX angles are undefined: ``|cos(beta)|`` is below the tolerance.

    Attributes:
        cos_beta: The value of ``cos(beta)`` that was found.
        tolerance: The tolerance it was compared with.
    """

    def __init__(self, cos_beta: float, tolerance: float) -> None:
        self.cos_beta = float(cos_beta)
        self.tolerance = float(tolerance)
        super().__init__(
            f"Euler ZYX singularity: cos(beta) = {cos_beta:.3e} is below {tolerance:.1e} "
            "(beta = +-pi/2, alpha and gamma are not separately defined)"
        )


class Unreachable(WeldoptError):
    """A target pose is outside the robot's workspace.

    Attributes:
        distance: How far beyond reach the wrist centre is [m] (positive), when known.
        sample: The seam sample index, when the target is part of a seam.
        waypoint: The seam waypoint index nearest to that sample, when known.
    """

    def __init__(
        self,
        message: str,
        *,
        distance: float | None = None,
        sample: int | None = None,
        waypoint: int | None = None,
    ) -> None:
        self.distance = distance
        self.sample = sample
        self.waypoint = waypoint
        super().__init__(message)


class Infeasible(WeldoptError):
    """A requested motion cannot respect the limits (e.g. travel speed too high).

    Attributes:
        joint: Index of the limiting joint (0-based), when known.
        sample: Index of the limiting sample, when known.
        feasible: The highest feasible value of the requested quantity, when known.
    """

    def __init__(
        self,
        message: str,
        *,
        joint: int | None = None,
        sample: int | None = None,
        feasible: float | None = None,
    ) -> None:
        self.joint = joint
        self.sample = sample
        self.feasible = feasible
        super().__init__(message)


class SolverFailed(WeldoptError):
    """A numerical solver did not reach a verified solution.

    Attributes:
        status: The solver's own status word (e.g. IPOPT's ``return_status``).
        result: The result object of the failed solve, when one exists.
    """

    def __init__(self, message: str, *, status: str | None = None, result: object = None) -> None:
        self.status = status
        self.result = result
        super().__init__(message)


class LimitViolation(WeldoptError):
    """A trajectory or torque profile exceeds a limit.

    Attributes:
        quantity: Which limit, e.g. ``"velocity"``, ``"jerk"``, ``"effort"``.
        joint: Index of the joint (0-based).
        ratio: Peak value divided by the limit (> 1).
    """

    def __init__(self, message: str, *, quantity: str, joint: int, ratio: float) -> None:
        self.quantity = quantity
        self.joint = joint
        self.ratio = ratio
        super().__init__(message)


class OutputError(WeldoptError):
    """A result cannot be written where it was asked to go.

    The folder holds files with weldopt's names that weldopt did not write, another weldopt
    process is writing it, or the file system refused (read-only, a file where a folder is
    expected, no space left).

    Attributes:
        path: The folder or file concerned.
        files: The names of the files concerned, when there are some.
    """

    def __init__(self, message: str, *, path: str | Path, files: tuple[str, ...] = ()) -> None:
        self.path = str(path)
        self.files = tuple(files)
        super().__init__(message)
