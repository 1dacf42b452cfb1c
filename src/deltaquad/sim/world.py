"""The static world of a MuJoCo scene (floor, shelves, obstacles) as plain shape records,
written into a run's ``log/meta.json`` (key ``world``) so that viewers draw the scene the
run flew in without rebuilding the model."""

from __future__ import annotations

import numpy as np


def world_geoms(model) -> list[dict]:
    """The static geoms of the world body of a MuJoCo model (floor, shelves, obstacles) as
    shape dicts {name, kind, size (full), pos, quat, rgba}; planes become thin boxes."""
    import mujoco

    out = []
    for gi in range(model.ngeom):
        if model.geom_bodyid[gi] != 0:
            continue
        typ = int(model.geom_type[gi])
        size = np.asarray(model.geom_size[gi], float)
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, gi) or f"geom_{gi}"
        pos = np.asarray(model.geom_pos[gi], float)
        if typ == mujoco.mjtGeom.mjGEOM_PLANE:
            hx = size[0] if size[0] > 0 else 10.0
            hy = size[1] if size[1] > 0 else 10.0
            kind, full, pos = "box", [2 * hx, 2 * hy, 0.02], pos - np.array([0.0, 0.0, 0.01])
        elif typ == mujoco.mjtGeom.mjGEOM_BOX:
            kind, full = "box", (2 * size).tolist()
        elif typ == mujoco.mjtGeom.mjGEOM_SPHERE:
            kind, full = "sphere", [2 * size[0]] * 3
        elif typ == mujoco.mjtGeom.mjGEOM_CYLINDER:
            kind, full = "cylinder", [2 * size[0], 2 * size[0], 2 * size[1]]
        else:
            continue
        rgba = np.asarray(model.geom_rgba[gi], float)
        out.append({"name": name, "kind": kind, "size": [float(v) for v in full], "pos": pos.tolist(),
                    "quat": np.asarray(model.geom_quat[gi], float).tolist(),
                    "rgba": [float(v) for v in rgba[:3]] + [1.0]})
    return out


def object_box(name: str, center, size, rgba=(0.75, 0.6, 0.2, 1.0)) -> dict:
    """A visual-only world shape (the item a pick goes for, say): a box of full ``size``
    centred at ``center`` [m]."""
    return {"name": name, "kind": "box", "size": [float(v) for v in size], "pos": [float(v) for v in center],
            "quat": [1.0, 0.0, 0.0, 0.0], "rgba": [float(v) for v in rgba]}
