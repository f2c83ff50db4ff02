"""A URDF's numbers under the robot file's rules, checked before Pinocchio reads the file.

Pinocchio's parser takes what it is given: a joint origin of 1e7 m, a negative mass (weldopt
then fell back to the 1 kg placeholder), a zero mesh scale, a negative cylinder radius, a zero
joint axis (a NaN fit), a ``<mimic>`` joint (planned as an independent one). The same rules
as the robot file (:mod:`weldopt.kinematics.robot_file`) apply here, through the same helper
(:func:`weldopt._schema.number_problem`): coordinates and lengths finite and at most
:data:`~weldopt.ceilings.MAX_COORDINATE` in magnitude, masses, radii, lengths, box sizes and
mesh scales > 0, joint axes non-zero. Each error is a :class:`~weldopt.errors.RobotFileError`
naming the file and the element, e.g. ``joint[joint_a3].origin`` or
``link[link_2].inertial.mass``.
"""

from __future__ import annotations

import math
from pathlib import Path
from xml.etree.ElementTree import Element

from weldopt._schema import number_problem
from weldopt.ceilings import MAX_COORDINATE
from weldopt.errors import RobotFileError

__all__ = ["check_urdf_values"]

_AXIS_TOL = 1e-12
"""Smallest norm of a joint axis (the parser normalises the others)."""

_INERTIA_KEYS = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")

# per geometry element: (attribute, count, must be > 0, bounded by MAX_COORDINATE)
_GEOMETRY: dict[str, tuple[tuple[str, int, bool, bool], ...]] = {
    "box": (("size", 3, True, True),),
    "cylinder": (("radius", 1, True, True), ("length", 1, True, True)),
    "capsule": (("radius", 1, True, True), ("length", 1, True, True)),
    "sphere": (("radius", 1, True, True),),
    "mesh": (("scale", 3, True, False),),
}


def check_urdf_values(root: Element, path: Path) -> None:
    """Refuse a URDF whose numbers break the robot file's rules, or that has a mimic joint.

    Args:
        root: The parsed ``<robot>`` element.
        path: The URDF file (for messages).

    Raises:
        RobotFileError: A value is not a number, not finite, out of range or zero where it must
            be positive; a joint axis is zero; a joint has ``<mimic>``. The field names the
            element (``joint[NAME].origin``, ``link[NAME].collision[K].geometry.cylinder``,
            ``link[NAME].visual[K]...``).
    """
    for joint in root.findall("joint"):
        name = joint.get("name", "?")
        where = f"joint[{name}]"
        mimic = joint.find("mimic")
        if mimic is not None:
            raise RobotFileError(
                path,
                f"{where}.mimic",
                f"{name!r} mimics joint {mimic.get('joint', '?')!r}; weldopt plans 6 "
                "independent joints and does not support mimic joints (remove <mimic> to plan "
                "it as an independent joint, or make it a fixed joint)",
            )
        _origin(joint, path, where)
        axis = joint.find("axis")
        if axis is not None and joint.get("type", "") != "fixed":
            xyz = _numbers(axis, "xyz", 3, path, f"{where}.axis")
            if xyz is not None and math.sqrt(sum(v * v for v in xyz)) < _AXIS_TOL:
                raise RobotFileError(
                    path, f"{where}.axis", f"xyz={axis.get('xyz')!r}: the axis must be non-zero"
                )
    for link in root.findall("link"):
        name = link.get("name", "?")
        where = f"link[{name}]"
        inertial = link.find("inertial")
        if inertial is not None:
            _origin(inertial, path, f"{where}.inertial")
            mass = inertial.find("mass")
            if mass is not None:
                _numbers(mass, "value", 1, path, f"{where}.inertial.mass", positive=True)
            inertia = inertial.find("inertia")
            if inertia is not None:
                for key in _INERTIA_KEYS:
                    if inertia.get(key) is not None:
                        _numbers(inertia, key, 1, path, f"{where}.inertial.inertia", bound=False)
        for kind in ("collision", "visual"):  # weldopt draws no visual; checked alike
            for k, element in enumerate(link.findall(kind)):
                _geometry(element, path, f"{where}.{kind}[{k}]")


def _geometry(element: Element, path: Path, where: str) -> None:
    """A ``<collision>`` or ``<visual>``: its origin, and its shape's sizes or mesh scale."""
    _origin(element, path, where)
    geometry = element.find("geometry")
    for shape in () if geometry is None else list(geometry):
        for attr, count, positive, bound in _GEOMETRY.get(shape.tag, ()):
            _numbers(
                shape,
                attr,
                count,
                path,
                f"{where}.geometry.{shape.tag}",
                positive=positive,
                bound=bound,
            )


def _origin(element: Element, path: Path, where: str) -> None:
    origin = element.find("origin")
    if origin is None:
        return
    _numbers(origin, "xyz", 3, path, f"{where}.origin")
    _numbers(origin, "rpy", 3, path, f"{where}.origin", bound=False)


def _numbers(
    element: Element,
    attr: str,
    count: int,
    path: Path,
    field: str,
    *,
    positive: bool = False,
    bound: bool = True,
) -> list[float] | None:
    """The ``count`` numbers of an attribute, each checked; ``None`` when it is absent."""
    text = element.get(attr)
    if text is None:
        return None
    parts = text.split()
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) != count:
        what = "a number" if count == 1 else f"{count} numbers"
        raise RobotFileError(path, field, f"{attr}={text!r}: expected {what}")
    for v in values:
        problem = number_problem(v, positive=positive, max_abs=MAX_COORDINATE if bound else None)
        if problem is not None:
            raise RobotFileError(path, field, f"{attr}={text!r}: {problem}")
    return values
