"""Delta workspace with joint limits: a reachability map and the largest
inscribed vertical cylinder.

A point is reachable when the core's inverse kinematics has a real knee-out
solution with every actuated joint inside [theta_min, theta_max] and every
passive joint's swing inside passive_max (docs/conventions.md). All point evaluations run
in one batched core call; numpy only reduces the resulting code arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import delta
from ..geometry import DeltaGeometry


@dataclass(frozen=True)
class Cylinder:
    """Vertical cylinder about the base's z axis, in D [m]."""

    radius: float
    z_min: float
    z_max: float

    @property
    def height(self) -> float:
        return self.z_max - self.z_min

    @property
    def volume(self) -> float:
        return math.pi * self.radius**2 * self.height


@dataclass(frozen=True)
class Workspace:
    """Reachability on a regular grid plus the inscribed cylinder.

    ``codes[i, j, k]`` is the core status of point (x[i], y[j], z[k]) (0 =
    reachable). ``slice_z`` / ``slice_radius`` give, per height, the largest
    disc about the z axis that is reachable on every sampled ring.
    """

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    codes: np.ndarray
    slice_z: np.ndarray
    slice_radius: np.ndarray
    cylinder: Cylinder
    volume: float  # reachable volume from the grid count [m^3]

    @property
    def reachable(self) -> np.ndarray:
        return self.codes == 0


def _largest_cylinder(z: np.ndarray, r: np.ndarray) -> Cylinder:
    """Maximise pi r^2 h over contiguous height ranges [z_i, z_j] with r = min r(z)."""
    best = Cylinder(0.0, float(z[0]), float(z[0]))
    n = len(z)
    for i in range(n):
        if r[i] <= 0:
            continue
        rmin = np.maximum(np.minimum.accumulate(r[i:]), 0.0)
        h = z[i:] - z[i]
        vol = math.pi * rmin**2 * h
        j = int(np.argmax(vol))
        if vol[j] > best.volume:
            best = Cylinder(float(rmin[j]), float(z[i]), float(z[i + j]))
    return best


def workspace(
    g: DeltaGeometry,
    *,
    spacing: float = 0.004,
    dz: float = 0.001,
    radial_step: float = 0.001,
    n_azimuth: int = 120,
) -> Workspace:
    """Reachability map of ``g`` on a grid of ``spacing`` [m] and its inscribed cylinder.

    The cylinder search samples heights every ``dz``, rings every
    ``radial_step`` and ``n_azimuth`` directions per ring: its radius is exact
    to within ``radial_step`` on the sampled rings.
    """
    for name, v in (("spacing", spacing), ("dz", dz), ("radial_step", radial_step)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"workspace {name} = {v!r} must be finite and > 0 m")
    if n_azimuth < 8:
        raise ValueError(f"workspace n_azimuth = {n_azimuth} must be >= 8")
    reach = g.base_radius + g.upper_arm + g.lower_arm
    x = np.arange(-reach, reach + spacing / 2, spacing)
    y = x.copy()
    z = np.arange(-(g.upper_arm + g.lower_arm), spacing / 2, spacing)
    P = np.stack(np.meshgrid(x, y, z, indexing="ij"), axis=-1)
    codes = delta.reachability(g, P.reshape(-1, 3)).reshape(P.shape[:3])

    zs = np.arange(-(g.upper_arm + g.lower_arm), 0.0, dz)
    rs = np.arange(0.0, g.upper_arm + g.lower_arm, radial_step)
    az = np.linspace(0.0, 2 * math.pi, n_azimuth, endpoint=False)
    ring = np.stack([np.cos(az), np.sin(az)], axis=-1)  # (naz, 2)
    pts = np.empty((len(zs), len(rs), len(az), 3))
    pts[..., 0] = rs[None, :, None] * ring[None, None, :, 0]
    pts[..., 1] = rs[None, :, None] * ring[None, None, :, 1]
    pts[..., 2] = zs[:, None, None]
    ok = (delta.reachability(g, pts.reshape(-1, 3)) == 0).reshape(pts.shape[:3]).all(axis=2)
    # Largest radius whose ring and every ring inside it are reachable.
    inside = np.logical_and.accumulate(ok, axis=1)
    n_ok = inside.sum(axis=1)
    slice_radius = np.where(n_ok > 0, rs[np.maximum(n_ok - 1, 0)], -1.0)
    cyl = _largest_cylinder(zs, slice_radius)
    volume = float((codes == 0).sum()) * spacing**3
    return Workspace(x, y, z, codes, zs, slice_radius, cyl, volume)
