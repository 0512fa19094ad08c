"""Shaft-to-shaft contacts in the MuJoCo scene: the endoscope against an instrument, or the two
instruments against each other (their capsules; see `robot.sim.scene`)."""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np

__all__ = ["ShaftContact", "shaft_contacts", "shaft_geom_table"]

_NAMES = ("camera", "left", "right")


class ShaftContact(NamedTuple):
    """One active contact between two shafts."""

    pair: str
    """"camera_left", "camera_right" or "left_right" (`robot.kinematics.clearance.PAIRS`)."""
    distance_m: float
    """Signed surface distance of the contact [m] (< 0: penetration)."""
    force_n: float
    """Normal force of the contact [N]."""
    pos_w: np.ndarray
    """Contact point, world frame [m], shape (3,)."""


def shaft_geom_table(ngeom: int, shaft_geoms: dict[str, np.ndarray]) -> np.ndarray:
    """Lookup geom id -> shaft index (0 camera, 1 left, 2 right; -1 none); index ngeom is
    for geom -1 (a flex contact)."""
    table = np.full(ngeom + 1, -1, dtype=np.int64)
    for k, name in enumerate(_NAMES):
        table[np.asarray(shaft_geoms[name], dtype=np.int64)] = k
    return table


def shaft_contacts(
    model: mujoco.MjModel, data: mujoco.MjData, table: np.ndarray
) -> tuple[ShaftContact, ...]:
    """Every active contact between geoms of two different shafts (`table` from
    `shaft_geom_table`), with its normal force (mj_contactForce)."""
    if not data.ncon:
        return ()
    geom = data.contact.geom
    a, b = table[geom[:, 0]], table[geom[:, 1]]
    idx = np.flatnonzero((a >= 0) & (b >= 0) & (a != b))
    out = []
    f6 = np.zeros(6)
    for i in idx:
        lo, hi = sorted((int(a[i]), int(b[i])))
        mujoco.mj_contactForce(model, data, int(i), f6)
        out.append(
            ShaftContact(
                f"{_NAMES[lo]}_{_NAMES[hi]}",
                float(data.contact.dist[i]),
                float(f6[0]),
                np.array(data.contact.pos[i]),
            )
        )
    return tuple(out)
