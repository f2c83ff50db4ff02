"""The red team's cases for the mesh cover (issue 27 item 2): odd meshes, each against a reference.

References: coal's distance from a point to the mesh's own tree (is a point the cover takes as
on the mesh within the tolerance of it?), the same model with the cover (and the convex hull)
switched off, and coal's own refusal of a hull whose vertex has 255 neighbours or more.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import trimesh
from _shelf import near_shelf, shelf_body

from weldopt import load_robot
from weldopt.planning.cell import mesh_cull
from weldopt.planning.cell.bodies import Cell
from weldopt.planning.cell.collision import build_collision_model
from weldopt.planning.cell.convex import convex_hull, qhull
from weldopt.planning.cell.cover import mesh_cover


@pytest.fixture(scope="module")
def robot():  # type: ignore[no-untyped-def]
    return load_robot("kuka_kr10r1420")


@pytest.mark.parametrize("sections", [256, 300])
def test_a_round_mesh_whose_hull_coal_refuses_keeps_its_tree(robot, sections: int) -> None:  # type: ignore[no-untyped-def]
    """A pipe's or a cylinder's cap of 256 sides: qhull fans it from one vertex (257 neighbours).

    coal's ``buildConvexRepresentation`` raised ``Too many neighbors`` (255 or more) inside
    the first near query, every query after it again (the mesh stayed pending).
    """
    pipe = trimesh.creation.annulus(r_min=0.04, r_max=0.05, height=0.3, sections=sections)
    cylinder = trimesh.creation.cylinder(0.05, 0.3, sections=sections)
    q = near_shelf(robot, 30)
    for mesh in (pipe, cylinder):
        T = np.eye(4)
        T[:3, :3] = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]  # lying along y
        body = shelf_body(mesh)
        body = dataclasses.replace(body, T_0_body=body.T_0_body @ T)
        d = build_collision_model(robot, Cell(bodies=(body,))).distances(q)
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(mesh_cull, "mesh_cover", lambda v, f: None)
            mp.setattr(mesh_cull, "convex_hull", lambda v, f: None)
            ref = build_collision_model(robot, Cell(bodies=(body,))).distances(q)
        assert np.allclose(d, ref, atol=1e-12) and (ref < 0.03).any()
    assert (
        qhull(np.asarray(pipe.vertices)) is None and mesh_cover(pipe.vertices, pipe.faces) is None
    )
    assert convex_hull(cylinder.vertices, cylinder.faces) is None


def test_a_pipe_of_fewer_sides_keeps_its_cover() -> None:
    pipe = trimesh.creation.annulus(r_min=0.04, r_max=0.05, height=0.3, sections=200)
    assert mesh_cover(pipe.vertices, pipe.faces) is not None
