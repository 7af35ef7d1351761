"""What one scan can see: its timing and ego motion, and the scatterers near it.

The first stage of rendering a scan (:mod:`fusionodom.sim.scan_renderer`): the sensor
pose and velocity at every row, the static scatterers within range (tile index), the
agents' scatterers, a fresh draw of the leaves of the foliage within range, the
occlusion buffer of every opaque segment and foliage edge nearby, and the row whose
beam sweeps across each scatterer.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from fusionodom.sim.occlusion import OcclusionBuffer, build_occlusion
from fusionodom.sim.scatterers import Scatterers
from fusionodom.sim.sensor import SensorModel
from fusionodom.sim.world import Scene, World

__all__ = ["Candidates", "ScanGeometry", "assign_rows", "gather", "scan_geometry"]

_TWO_PI = 2.0 * np.pi


@dataclass(frozen=True, eq=False)
class ScanGeometry:
    """Timing and ego motion of one scan.

    Attributes:
        t_rows: ``(A,)`` time of each row (s since the route start).
        poses: ``(A, 3)`` world sensor pose at each row.
        velocity: ``(A, 2)`` world sensor velocity at each row (m/s).
        cell_poses: ``(C, 3)`` world sensor pose when the beam points at each
            occlusion cell's centre.
    """

    t_rows: NDArray[np.float64]
    poses: NDArray[np.float64]
    velocity: NDArray[np.float64]
    cell_poses: NDArray[np.float64]


def scan_geometry(scene: Scene, model: SensorModel, t_first_s: float) -> ScanGeometry:
    """Ego poses and velocities at every row (and occlusion cell) of a scan.

    Args:
        scene: the scene.
        model: the sensor model.
        t_first_s: time of the scan's first row (s since the route start).
    """
    cfg = model.config
    t_rows = t_first_s + model.row_offsets_us * 1e-6
    cells = cfg.occlusion_cells
    alpha = (np.arange(cells) + 0.5) * (_TWO_PI / cells)
    # The beam points at azimuth α when it has turned (α − a₀) since row 0.
    t_cells = t_first_s + np.mod(alpha - model.azimuths[0], _TWO_PI) / (_TWO_PI * cfg.rotation_hz)
    return ScanGeometry(
        t_rows=t_rows,
        poses=scene.ego.pose(t_rows),
        velocity=scene.ego.world_velocity(t_rows),
        cell_poses=scene.ego.pose(t_cells),
    )


@dataclass(frozen=True, eq=False)
class Candidates:
    """Scatterers near one scan, with their owner and the owners' motion per row.

    Attributes:
        sc: the scatterers (agents' in their owner's body frame).
        owner: ``(N,)`` owner of each (0: the static world, k: agent k − 1).
        approx_xy: ``(N, 2)`` world positions at mid-scan (for row assignment).
        pose_tab: ``(K + 1, A, 3)`` world pose of each owner at each row's time
            (owner 0: the identity).
        vel_tab: ``(K + 1, A, 3)`` each owner's world velocity ``(v_x, v_y, ω)``
            then (m/s, rad/s; owner 0: zero).
    """

    sc: Scatterers
    owner: NDArray[np.intp]
    approx_xy: NDArray[np.float64]
    pose_tab: NDArray[np.float64]
    vel_tab: NDArray[np.float64]


def gather(
    scene: Scene, model: SensorModel, geo: ScanGeometry, rng: np.random.Generator
) -> tuple[Candidates, OcclusionBuffer]:
    """Candidate scatterers (with their owners' row poses and velocities) and occlusion.

    This scan's leaves are drawn here (a fresh realisation of the foliage medium).
    """
    cfg = model.config
    a = cfg.num_azimuths
    mid = geo.poses[a // 2]
    travel = float(np.hypot(*(geo.poses[-1, :2] - geo.poses[0, :2])))
    reach = cfg.max_range_m + 0.5 * travel + 2.0
    world = scene.world
    idx = static_candidates(world, model, mid, reach, 0.5 * travel)
    leaves = (
        world.leaves.sample(world.leaves_near(mid, reach), rng)
        if world.leaves is not None
        else None
    )
    parts = [world.scatterers.take(idx)]
    owners = [np.zeros(idx.size, np.intp)]
    approx = [world.scatterers.xy[idx]]
    if leaves is not None and len(leaves):
        parts.append(leaves)
        owners.append(np.zeros(len(leaves), np.intp))
        approx.append(leaves.xy)
    # Owner 0 is the static world: identity pose, zero velocity.
    owner_pose = [np.zeros((a, 3))]
    owner_vel = [np.zeros((a, 2))]
    owner_omega = [np.zeros(a)]
    seg_ids = world.segments_near(mid, reach)
    seg_p0 = [world.segments.p0[seg_ids]]
    seg_p1 = [world.segments.p1[seg_ids]]
    seg_id = [seg_ids.astype(np.int64)]
    next_id = len(world.segments)
    t_mid = geo.t_rows[a // 2]
    for agent in scene.agents:
        pm = agent.trajectory.pose(t_mid)
        if (
            not agent.active(t_mid)
            or np.hypot(pm[0] - mid[0], pm[1] - mid[1]) > reach + agent.radius_m + 40.0
        ):
            next_id += len(agent.segments)
            continue
        k = len(owner_pose)
        poses = agent.trajectory.pose(geo.t_rows)
        owner_pose.append(poses)
        owner_vel.append(agent.trajectory.world_velocity(geo.t_rows))
        owner_omega.append(agent.trajectory.body_velocity(geo.t_rows)[:, 2])
        body = agent.scatterers
        # Agent surfaces get global ids after the static segments.
        seg = np.where(body.segment >= 0, body.segment + next_id, -1).astype(np.int32)
        parts.append(replace(body, segment=seg))
        owners.append(np.full(len(body), k, np.intp))
        c, s = np.cos(pm[2]), np.sin(pm[2])
        bx, by = body.xy[:, 0], body.xy[:, 1]
        approx.append(np.stack([pm[0] + c * bx - s * by, pm[1] + s * bx + c * by], axis=1))
        # Its outline at the moment the beam sweeps across it (one pose per scan).
        bearing = np.arctan2(pm[1] - mid[1], pm[0] - mid[0]) - mid[2]
        j_hit = int(np.round(np.mod(bearing - model.azimuths[0], _TWO_PI) / model.row_step)) % a
        ph = poses[j_hit]
        ch, sh = np.cos(ph[2]), np.sin(ph[2])

        def to_world(q: NDArray[np.float64], ph=ph, ch=ch, sh=sh) -> NDArray[np.float64]:
            return np.stack(
                [ph[0] + ch * q[:, 0] - sh * q[:, 1], ph[1] + sh * q[:, 0] + ch * q[:, 1]], axis=1
            )

        seg_p0.append(to_world(agent.segments.p0))
        seg_p1.append(to_world(agent.segments.p1))
        seg_id.append(np.arange(len(agent.segments), dtype=np.int64) + next_id)
        next_id += len(agent.segments)
    fol = world.foliage_near(mid, reach)
    occ = build_occlusion(
        cell_poses=geo.cell_poses,
        seg_p0=np.concatenate(seg_p0),
        seg_p1=np.concatenate(seg_p1),
        seg_id=np.concatenate(seg_id),
        fol_p0=world.foliage.p0[fol],
        fol_p1=world.foliage.p1[fol],
        fol_out=world.foliage.outward[fol],
        loss_db_per_m=world.foliage_loss_db_per_m,
        margin_m=cfg.occlusion_margin_m,
    )
    cand = Candidates(
        sc=Scatterers.concat(parts),
        owner=np.concatenate(owners),
        approx_xy=np.concatenate(approx),
        pose_tab=np.stack(owner_pose),
        vel_tab=np.concatenate([np.stack(owner_vel), np.stack(owner_omega)[..., None]], axis=-1),
    )
    return cand, occ


def static_candidates(
    world: World, model: SensorModel, mid: NDArray[np.float64], reach: float, half_travel: float
) -> NDArray[np.intp]:
    """Static scatterers within reach that could possibly show in this scan.

    Two exact, cheap bounds drop the rest before anything else is computed: a
    one-sided surface whose back faces the sensor's whole path over the scan (more
    than ``half_travel`` + 1 m behind its plane as seen from the mid-scan pose), and
    a scatterer whose best case — on boresight, at normal incidence with its specular
    lobe, unoccluded, at its smallest possible range — is 30 dB below the noise.
    """
    idx = world.query(mid, reach)
    sc = world.scatterers
    xy = sc.xy[idx]
    dx = xy[:, 0] - mid[0]
    dy = xy[:, 1] - mid[1]
    r = np.hypot(dx, dy)
    nrm = sc.normal[idx]
    behind = (nrm[:, 0] * dx + nrm[:, 1] * dy) > half_travel + 1.0  # normal points away
    behind &= ~sc.two_sided[idx]
    r_min = np.maximum(r - half_travel, 0.5)
    best = model.radar_constant * sc.rcs[idx] * (1.0 + sc.specular[idx]) * model.range_gain(r_min)
    keep = (r <= reach) & ~behind & (best > 1e-3)
    return idx[keep]


def assign_rows(xy: NDArray[np.float64], model: SensorModel, geo: ScanGeometry) -> NDArray[np.intp]:
    """Row whose beam sweeps across each point (fixed point of ``a_j = bearing_j``)."""
    a = model.config.num_azimuths
    mid = geo.poses[a // 2]
    j = np.full(xy.shape[0], a // 2, np.intp)
    a0 = model.azimuths[0]
    inv = 1.0 / model.row_step
    sel = np.arange(xy.shape[0])
    for it in range(3):
        p = mid if it == 0 else geo.poses[j[sel]].T
        dx = (xy[sel, 0] - p[0]).astype(np.float32)
        dy = (xy[sel, 1] - p[1]).astype(np.float32)
        alpha = np.arctan2(dy, dx) - np.asarray(p[2] + a0, dtype=np.float32)
        j[sel] = np.rint(np.mod(alpha, np.float32(_TWO_PI)) * np.float32(inv)).astype(np.intp) % a
        if it == 1:
            # The iteration contracts by (v / r) / (2π f_rot): after two steps only
            # points within 40 m can still be a row off.
            sel = sel[dx * dx + dy * dy < np.float32(1600.0)]
    return j
