"""Synthetic hop trajectories on the Eros mesh for the viewer and report-figure tests: an arc between two
sites raised by h sin(pi tau) along the chord midpoint's outward direction, exact clearance from
``hoplib.models.geometry.signed_clearance``, linear mass depletion, thrust along +z in the first and last
tenth."""

from __future__ import annotations

import numpy as np
import pandas as pd

from hoplib.studies import Trajectory

SITES = {"P1": [-0.116, -3.076, 0.942], "P2": [-17.578, -1.471, -0.551], "P4": [8.325, -2.547, 5.859]}


def arc_trajectory(shape, a: str, b: str, mission: str, seed: int, height_km: float = 4.0,
                   n: int = 121, tf_s: float = 5400.0, fuel_kg: float = 1.5) -> Trajectory:
    from hoplib.models.geometry import signed_clearance

    A, B = np.asarray(SITES[a], float), np.asarray(SITES[b], float)
    tau = np.linspace(0.0, 1.0, n)
    mid = 0.5 * (A + B)
    up = mid / np.linalg.norm(mid)
    r = (1 - tau)[:, None] * A + tau[:, None] * B + (height_km * np.sin(np.pi * tau))[:, None] * up
    t = tau * tf_s
    v = np.gradient(r, t, axis=0)
    m = 250.0 - fuel_kg * tau
    T = np.zeros((n, 3))
    burn = (tau < 0.1) | (tau > 0.9)
    T[burn, 2] = 0.01  # 10 N along +z, kN
    u = T / m[:, None]
    clearance = signed_clearance(shape, r)
    cruise = (tau > 0.05) & (tau < 0.95)
    meta = {"mission": mission, "seed": seed, "fuel_kg": fuel_kg, "origin": a, "target": b}
    return Trajectory(t=t, r=r, v=v, m=m, T=T, u=u, sigma=np.linalg.norm(u, axis=1), clearance=clearance,
                      cruise=cruise, meta=meta)


def write_trajectory_file(path, tr: Trajectory) -> None:
    """The Parquet layout of ``hoplib.steps.trajectory.write_trajectory`` (columns and units
    TRAJECTORY_UNITS)."""
    from hoplib.io import TRAJECTORY_UNITS, write_parquet

    df = pd.DataFrame({"t": tr.t, "x": tr.r[:, 0], "y": tr.r[:, 1], "z": tr.r[:, 2], "vx": tr.v[:, 0],
                       "vy": tr.v[:, 1], "vz": tr.v[:, 2], "m": tr.m, "Tx": tr.T[:, 0], "Ty": tr.T[:, 1],
                       "Tz": tr.T[:, 2], "ux": tr.u[:, 0], "uy": tr.u[:, 1], "uz": tr.u[:, 2],
                       "sigma": tr.sigma, "clearance": tr.clearance, "cruise": tr.cruise})
    write_parquet(df, path, tr.meta, TRAJECTORY_UNITS)


def catalog(shape) -> list[Trajectory]:
    """Three missions on seed 0, one of them also on seed 1."""
    return [arc_trajectory(shape, "P1", "P4", "M03", 0),
            arc_trajectory(shape, "P1", "P2", "M01", 0, 6.0),
            arc_trajectory(shape, "P2", "P4", "M06", 0, 8.0),
            arc_trajectory(shape, "P1", "P4", "M03", 1, 3.0)]
