"""True tool-tip contact force: mj_contactForce over the tip's contacts with the tissue flex."""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np

__all__ = ["ContactForce", "tip_contact_force"]


class ContactForce(NamedTuple):
    """Net force the tissue exerts on a tool tip, in world coordinates."""

    force_w_n: np.ndarray
    """Force on the tip [N], world frame, shape (3,)."""
    force_n: float
    """Its magnitude [N]."""
    normal_n: float
    """Component along the undeformed tissue normal [N] (> 0: the tissue pushes back)."""
    tangential_n: float
    """Magnitude of the component in the tissue plane [N] (traction)."""
    n_contacts: int
    """Number of active tip-tissue contacts."""


def tip_contact_force(model: mujoco.MjModel, data: mujoco.MjData, tip_geoms: np.ndarray,
                      flex_id: int, normal_w: np.ndarray) -> ContactForce:
    """Sum the contact forces between the geoms `tip_geoms` and flex `flex_id`.

    mj_contactForce gives the force in the contact frame (rows of `frame`: normal first,
    pointing from the first to the second element); the force acts on the second element, so
    it is negated where the tip is the first.
    """
    total = np.zeros(3)
    f6 = np.zeros(6)
    count = 0
    for i in range(data.ncon):
        con = data.contact[i]
        g0, g1 = con.geom
        if g1 in tip_geoms and con.flex[0] == flex_id:
            sign = 1.0
        elif g0 in tip_geoms and con.flex[1] == flex_id:
            sign = -1.0
        else:
            continue
        mujoco.mj_contactForce(model, data, i, f6)
        total += sign * (con.frame.reshape(3, 3).T @ f6[:3])
        count += 1
    n = np.asarray(normal_w, dtype=float)
    normal = float(total @ n)
    tangential = float(np.linalg.norm(total - normal * n))
    return ContactForce(total, float(np.linalg.norm(total)), normal, tangential, count)
