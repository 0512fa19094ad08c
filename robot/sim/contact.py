"""True tool-tip contact force: mj_contactForce over the tip's contacts with the tissue flex."""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np

__all__ = ["ContactForce", "geom_tool_table", "tip_contact_force", "tool_contact_forces"]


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


def geom_tool_table(ngeom: int, tools: list[np.ndarray]) -> np.ndarray:
    """Lookup geom id -> tool index (-1 for geoms of no tool); index ngeom is for geom -1."""
    table = np.full(ngeom + 1, -1, dtype=np.int64)
    for k, geoms in enumerate(tools):
        table[np.asarray(geoms, dtype=np.int64)] = k
    return table


def tool_contact_forces(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    table: np.ndarray,
    n_tools: int,
    flex_id: int,
    normal_w: np.ndarray,
) -> list[ContactForce]:
    """Sum, per tool, the contact forces between its geoms (`table`) and flex `flex_id`.

    mj_contactForce gives the force in the contact frame (rows of `frame`: normal first,
    pointing from the first to the second element); the force acts on the second element, so
    it is negated where the tool is the first.
    """
    totals = np.zeros((n_tools, 3))
    counts = np.zeros(n_tools, dtype=np.int64)
    if data.ncon:
        geom, flex = data.contact.geom, data.contact.flex  # (ncon, 2) arrays, one read each
        tool1, tool0 = table[geom[:, 1]], table[geom[:, 0]]  # geom -1 indexes the last (-1)
        second = (tool1 >= 0) & (flex[:, 0] == flex_id)
        first = (tool0 >= 0) & (flex[:, 1] == flex_id)
        idx = np.flatnonzero(second | first)
        if idx.size:
            frames = data.contact.frame[idx].reshape(-1, 3, 3)
            f6 = np.zeros(6)
            for k, i in enumerate(idx):
                mujoco.mj_contactForce(model, data, int(i), f6)
                if second[i]:
                    tool, sign = tool1[i], 1.0
                else:
                    tool, sign = tool0[i], -1.0
                totals[tool] += sign * (frames[k].T @ f6[:3])
                counts[tool] += 1
    n = np.asarray(normal_w, dtype=float)
    out = []
    for k in range(n_tools):
        total = totals[k]
        normal = float(total @ n)
        out.append(
            ContactForce(
                total,
                float(np.sqrt(total @ total)),
                normal,
                float(np.linalg.norm(total - normal * n)),
                int(counts[k]),
            )
        )
    return out


def tip_contact_force(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    tip_geoms: np.ndarray,
    flex_id: int,
    normal_w: np.ndarray,
) -> ContactForce:
    """The force of flex `flex_id` on the geoms `tip_geoms` (one tool)."""
    table = geom_tool_table(model.ngeom, [tip_geoms])
    return tool_contact_forces(model, data, table, 1, flex_id, normal_w)[0]
