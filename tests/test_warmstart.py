"""Warm start (paper Sec. III-A): Bezier kinematics, inverse dynamics, J_BO penalty, GP-BO reproducibility,
and the straight-chord vs BO reference on Eros."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from hoplib.config import schema_defaults
from hoplib.models.body import mission_catalog
from hoplib.warmstart import (
    ACCEL_UNITS,
    BezierCost,
    WarmStartLeg,
    bezier_curve,
    bezier_design,
    bo_warmstart,
    clearance_penalty,
    jbo,
    line_warmstart,
    required_control,
    snap_to_box,
    straight_line,
)

REPO = Path(__file__).resolve().parents[1]
OMEGA = 3.312e-4  # rad/s, paper Table II
MU = 4.463e-4  # km^3/s^2, paper Table II
SC = {"thrust_max_kN": 0.01, "m_wet_kg": 250.0}
WS = schema_defaults("warmstart")  # the schema is the only home of the defaults


class PointMass:
    """Analytic Kepler field g = -mu r / |r|^3 (reference for the inverse-dynamics checks)."""

    def __init__(self, mu: float = MU) -> None:
        self.mu = mu

    def field(self, P):
        P = np.asarray(P, float)
        r = np.linalg.norm(P, axis=1)
        g = -self.mu * P / r[:, None] ** 3
        J = self.mu * (3 * np.einsum("ni,nj->nij", P, P) / r[:, None, None] ** 5
                       - np.eye(3) / r[:, None, None] ** 3)
        return g, J


class ZeroGravity:
    def field(self, P):
        n = len(P)
        return np.zeros((n, 3)), np.zeros((n, 3, 3))


def _far(points):
    """Clearance provider for free space: every point 100 km from any surface."""
    return np.full(len(points), 100.0)


@pytest.fixture(scope="module")
def cfg() -> dict:
    return yaml.safe_load((REPO / "config" / "config.yaml").read_text())


@pytest.fixture(scope="module")
def catalog(shape, cfg):
    return mission_catalog(shape, cfg["sites_km"], cfg["missions"], MU, 8.43)


@pytest.fixture(scope="module")
def gravity(shape, cfg):
    from hoplib.models.gravity.polyhedron import PolyhedralGravity

    return PolyhedralGravity(shape, cfg["body"]["density_kg_m3"])


@pytest.fixture(scope="module")
def core_catalog(core_shape, cfg):
    """The missions snapped to the paper's mesh, or to the stand-in body without the PDS files."""
    return mission_catalog(core_shape, cfg["sites_km"], cfg["missions"], MU, 8.43)


@pytest.fixture(scope="module")
def core_gravity(core_shape, cfg):
    from hoplib.models.gravity.polyhedron import PolyhedralGravity

    return PolyhedralGravity(core_shape, cfg["body"]["density_kg_m3"])


# ------------------------------------------------------------------------------------------ kinematics
def test_bezier_endpoints_and_derivatives():
    """Reference: the closed-form quadratic Bezier, r'(0) = 2(P1-P0), r'(1) = 2(P2-P1),
    r'' = 2(P0 - 2P1 + P2); derivatives also checked by central differences."""
    P0, P1, P2 = np.array([1.0, -2.0, 3.0]), np.array([7.0, 4.0, -5.0]), np.array([-3.0, 0.5, 2.0])
    r, dr, ddr = bezier_curve(P0, P1, P2, 101)
    assert np.array_equal(r[0], P0) and np.array_equal(r[-1], P2)
    np.testing.assert_allclose(dr[0], 2 * (P1 - P0), atol=1e-14)
    np.testing.assert_allclose(dr[-1], 2 * (P2 - P1), atol=1e-14)
    np.testing.assert_allclose(ddr, np.tile(2 * (P0 - 2 * P1 + P2), (101, 1)), atol=1e-14)
    tau = np.linspace(0, 1, 101)
    mid = 0.25 * P0 + 0.5 * P1 + 0.25 * P2
    np.testing.assert_allclose(r[50], mid, atol=1e-14)
    h = tau[1] - tau[0]
    np.testing.assert_allclose((r[2:] - r[:-2]) / (2 * h), dr[1:-1], atol=1e-11)
    np.testing.assert_allclose((r[2:] - 2 * r[1:-1] + r[:-2]) / h**2, ddr[1:-1], atol=1e-8)
    _, B, _, _ = bezier_design(7)
    np.testing.assert_allclose(B.sum(axis=1), 1.0, atol=1e-15)  # partition of unity


def test_straight_line_reference():
    """Reference: uniform chord r = r0 + tau (rf - r0), velocity (rf - r0)/tf; equals the Bezier with
    P1 at the chord midpoint."""
    r0, rf = np.array([-17.0, -1.0, 0.0]), np.array([15.0, -3.0, 0.5])
    r, v = straight_line(r0, rf, 5400.0, 301)
    assert r.shape == v.shape == (301, 3)
    assert np.array_equal(r[0], r0) and np.array_equal(r[-1], rf)
    np.testing.assert_allclose(v * 5400.0, np.tile(rf - r0, (301, 1)), rtol=1e-14)
    rb, drb, _ = bezier_curve(r0, 0.5 * (r0 + rf), rf, 301)
    np.testing.assert_allclose(r, rb, atol=1e-12)
    np.testing.assert_allclose(v, drb / 5400.0, atol=1e-16)


# ------------------------------------------------------------------------------------ inverse dynamics
def _rot(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def test_inertially_fixed_point_needs_no_thrust():
    """Reference: a point at rest in the inertial frame, no gravity.  In the frame rotating at omega it
    moves on r(t) = Rz(-wt) r_I, v = -w z x r, a = -w^2 (x, y, 0): the Coriolis and centrifugal terms
    must cancel exactly (checks the signs of 2 Omega v and Omega^2 r)."""
    rI = np.array([12.0, -5.0, 3.0])
    t = np.linspace(0, 8000.0, 9)
    r = np.array([_rot(-OMEGA * tk) @ rI for tk in t])
    v = np.stack([OMEGA * r[:, 1], -OMEGA * r[:, 0], np.zeros(9)], axis=1)
    a = np.stack([-(OMEGA**2) * r[:, 0], -(OMEGA**2) * r[:, 1], np.zeros(9)], axis=1)
    u = required_control(r, v, a, np.zeros((9, 3)), OMEGA)
    assert np.max(np.abs(u)) < 1e-20
    # and the terms are not trivially zero: the Coriolis part alone is 2 w^2 |r_xy|
    assert np.linalg.norm(required_control(r, v, np.zeros_like(a), np.zeros_like(a), OMEGA)[0]) > 1e-7


def test_kepler_circular_orbit_needs_no_thrust():
    """Reference: an inclined inertial circular Kepler orbit (n^2 a^3 = mu) seen from the rotating frame,
    with the analytic point-mass field; u_req must vanish to roundoff."""
    a_km, inc = 40.0, 0.4
    n = math.sqrt(MU / a_km**3)
    t = np.linspace(0, 20000.0, 11)
    Rinc = np.array([[1, 0, 0], [0, np.cos(inc), -np.sin(inc)], [0, np.sin(inc), np.cos(inc)]])
    pI = np.stack([np.cos(n * t), np.sin(n * t), 0 * t], 1) * a_km @ Rinc.T
    vI = np.stack([-np.sin(n * t), np.cos(n * t), 0 * t], 1) * a_km * n @ Rinc.T
    aI = -(n**2) * pI
    w = np.array([0.0, 0.0, OMEGA])
    r = np.array([_rot(-OMEGA * tk) @ p for tk, p in zip(t, pI, strict=True)])
    vrel = np.array([_rot(-OMEGA * tk) @ q for tk, q in zip(t, vI, strict=True)]) - np.cross(w, r)
    aIr = np.array([_rot(-OMEGA * tk) @ q for tk, q in zip(t, aI, strict=True)])
    arel = aIr - 2 * np.cross(w, vrel) - np.cross(w, np.cross(w, r))
    g, _ = PointMass().field(r)
    u = required_control(r, vrel, arel, g, OMEGA)
    assert np.max(np.linalg.norm(u, axis=1)) < 1e-18 * 1e6 * np.max(np.linalg.norm(g, axis=1)) + 1e-18


def test_synchronous_hover_bezier_cost_is_zero():
    """Reference: a point held at rest at the synchronous radius (mu / w^2)^(1/3) of a point mass, where
    gravity balances the centrifugal term; the degenerate Bezier P0 = P1 = P2 there needs u_req = 0,
    and with free-space clearance J_BO = 0.  Moving off the synchronous radius must cost thrust."""
    rs = (MU / OMEGA**2) ** (1.0 / 3.0)
    p = np.array([rs / math.sqrt(2), rs / math.sqrt(2), 0.0])
    cost = BezierCost(p, p, 3600.0, PointMass(), _far, SC["thrust_max_kN"] / SC["m_wet_kg"], OMEGA, WS)
    t = cost.terms(p)
    assert np.max(np.abs(t["u_req"])) < 1e-18
    assert t["j_bo"] < 1e-20
    q = 1.1 * p
    t2 = BezierCost(q, q, 3600.0, PointMass(), _far, 4e-5, OMEGA, WS).terms(q)
    assert np.max(np.linalg.norm(t2["u_req"], axis=1)) > 1e-9


def test_effort_and_thrust_terms():
    """Reference: J_BO terms recomputed by hand from u_req on the stride-5 nodes; unit conversion
    m/s^2 = 1e3 km/s^2 scales the effort term by 1e6; the thrust penalty switches on only above u_max."""
    r0, rf, P1 = np.array([20.0, 0.0, 0.0]), np.array([0.0, 22.0, 1.0]), np.array([14.0, 14.0, 5.0])
    umax = SC["thrust_max_kN"] / SC["m_wet_kg"]
    s_km = dict(WS, accel_unit="km/s^2", n_nodes=60)
    s_m = dict(WS, accel_unit="m/s^2", n_nodes=60)
    tk = BezierCost(r0, rf, 3000.0, PointMass(), _far, umax, OMEGA, s_km).terms(P1)
    tm = BezierCost(r0, rf, 3000.0, PointMass(), _far, umax, OMEGA, s_m).terms(P1)
    assert len(tk["u_req"]) == 13  # nodes 0, 5, ..., 60
    un = np.linalg.norm(tk["u_req"], axis=1)
    assert tk["effort"] == pytest.approx(0.1 * np.sum(un**2), rel=1e-12)
    assert tm["effort"] == pytest.approx(1e6 * tk["effort"], rel=1e-12)
    assert tk["clearance"] == 0.0 and tk["thrust"] == 0.0  # slow hop: below u_max
    # the same arc flown 20x faster needs ~400x the kinematic acceleration, beyond u_max = 4e-5 km/s^2
    fast = BezierCost(r0, rf, 150.0, PointMass(), _far, umax, OMEGA, s_m).terms(P1)
    un_f = np.linalg.norm(fast["u_req"], axis=1) * 1e3
    assert np.any(un_f > umax * 1e3)
    assert fast["thrust"] == pytest.approx(1000.0 * np.sum(np.maximum(0, un_f - umax * 1e3) ** 2), rel=1e-12)
    assert fast["thrust"] > 0
    assert set(ACCEL_UNITS) == {"km/s^2", "m/s^2", "mm/s^2"}


def test_clearance_penalty_values():
    """Reference: the paper's piecewise c(phi) with phi_buf = 0.5 km, evaluated by hand."""
    phi = np.array([-1.0, -0.1, 0.0, 0.25, 0.4999, 0.5, 3.0])
    c = clearance_penalty(phi, 0.5)
    expect = [1e6 + math.e**20, 1e6 + math.e**2, math.e**10, math.e**5, math.exp(20 * 0.0001), 0.0, 0.0]
    np.testing.assert_allclose(c, expect, rtol=1e-12)
    assert np.isfinite(clearance_penalty(np.array([-50.0]))).all()  # capped exponent


def test_bad_input_is_rejected():
    """Clear errors for malformed arguments."""
    p = np.zeros(3)
    with pytest.raises(ValueError, match="accel_unit"):
        BezierCost(p, p + 1, 100.0, ZeroGravity(), _far, 4e-5, OMEGA, dict(WS, accel_unit="ft/s^2"))
    with pytest.raises(ValueError, match="tf_s"):
        straight_line(p, p + 1, -5.0, 10)
    with pytest.raises(ValueError, match="P1"):
        bezier_curve(p, np.zeros(2), p, 10)
    with pytest.raises(ValueError, match="m_wet_kg"):
        jbo(p, WarmStartLeg(p, p + 1, 100.0, OMEGA), ZeroGravity(), _far, None, {"thrust_max_kN": 0.01})
    with pytest.raises(TypeError, match="field"):
        BezierCost(p, p + 1, 100.0, object(), _far, 4e-5, OMEGA, WS)
    with pytest.raises(ValueError, match="missing key"):  # no defaults outside the schema
        BezierCost(p, p + 1, 100.0, ZeroGravity(), _far, 4e-5, OMEGA, {"accel_unit": "m/s^2"})


# ------------------------------------------------------------------------------------------- on Eros
def test_straight_chords_penetrate_eros(shape, catalog, gravity, cfg):
    """Reference: trimesh signed distance (independent of hoplib.models.geometry; sign flipped, trimesh is
    + inside).  The long-axis chord P2->P3 (M05) runs deep inside the body (> 1 km); M02 too."""
    import trimesh

    mesh = trimesh.Trimesh(shape.vertices, shape.faces, process=False)
    for mid, depth in (("M05", 1.0), ("M02", 1.0)):
        m = catalog[mid]
        leg = WarmStartLeg(m.origin.position, m.target.position, 5400.0, OMEGA)
        ws = line_warmstart(leg, gravity, shape, cfg["warmstart"], cfg["spacecraft"])
        assert ws.init == "line" and not ws.clears
        assert ws.max_penetration_km > depth
        ref = -trimesh.proximity.signed_distance(mesh, ws.r)
        assert ws.max_penetration_km == pytest.approx(-ref.min(), abs=1e-6)


def _m02_bo(catalog, gravity, shape, cfg, seed, n_trials=15):
    m = catalog["M02"]
    s = dict(cfg["warmstart"], n_trials=n_trials)
    leg = WarmStartLeg(m.origin.position, m.target.position, 5400.0, OMEGA)
    return bo_warmstart(leg, gravity, shape, s, cfg["spacecraft"], seed)


def test_bo_is_reproducible_per_seed(core_catalog, core_gravity, core_shape, cfg):
    """Same seed -> identical control point and trial history; a different seed explores differently."""
    catalog, gravity, shape = core_catalog, core_gravity, core_shape
    a = _m02_bo(catalog, gravity, shape, cfg, 0)
    b = _m02_bo(catalog, gravity, shape, cfg, 0)
    c = _m02_bo(catalog, gravity, shape, cfg, 1)
    assert a.n_trials == 15 and a.trials.shape == (15, 4)
    assert np.array_equal(a.p1_km, b.p1_km) and a.j_bo == b.j_bo
    assert np.array_equal(a.trials, b.trials)
    assert not np.array_equal(a.trials[:, :3], c.trials[:, :3])
    assert np.all(np.abs(a.trials[:, :3]) <= 15.0)
    assert a.j_bo == pytest.approx(a.trials[:, 3].min(), rel=1e-12)


def test_snap_to_box_puts_the_bits_optuna_loses_back_on_the_face():
    """Optuna returns the box bound 15 as 14.999999999999996 for some seeds (observed on M02, seeds 2, 4, 8
    of the paper config): snapped to the face, so that seeds on the same corner hold the same point;
    interior coordinates and the given array stay as they are."""
    p = np.array([14.999999999999996, -14.999999999999996, 3.2])
    got = snap_to_box(p, 15.0)
    assert got.tolist() == [15.0, -15.0, 3.2]
    assert p[0] == 14.999999999999996  # not modified in place
    assert snap_to_box([14.9999, -14.99, 0.0], 15.0).tolist() == [14.9999, -14.99, 0.0]
    assert snap_to_box([15.0, -15.0, 15.0], 15.0).tolist() == [15.0, -15.0, 15.0]


def test_bo_reference_beats_straight_line_on_m02(catalog, gravity, shape, cfg):
    """Reference: hoplib.models.geometry clearance of both references and the exact Bezier through P1*.
    The BO reference for M02 (P1->P3) clears the body; the straight chord penetrates by > 1 km."""
    m = catalog["M02"]
    bo = _m02_bo(catalog, gravity, shape, cfg, 0, n_trials=25)  # seed 0 clears from 25 trials on
    leg = WarmStartLeg(m.origin.position, m.target.position, 5400.0, OMEGA)
    line = line_warmstart(leg, gravity, shape, cfg["warmstart"], cfg["spacecraft"])
    assert bo.clears and bo.max_penetration_km == 0.0
    assert line.max_penetration_km > 1.0
    assert bo.j_bo < line.j_bo
    r, v = bo.reference(len(bo.r))
    np.testing.assert_allclose(r, bo.r, atol=1e-12)
    np.testing.assert_allclose(v, bo.v, atol=1e-15)
    assert np.array_equal(bo.r[0], m.origin.position) and np.array_equal(bo.r[-1], m.target.position)
    assert bo.r.shape == (cfg["warmstart"]["n_nodes"] + 1, 3)


def test_settings_dataclass_and_units(core_shape, core_catalog, core_gravity, cfg):
    """WarmStartSettings from hoplib.config is accepted like the dict; the configured accel unit only
    rescales the effort term (reference: the same candidate evaluated in km/s^2)."""
    shape, catalog, gravity = core_shape, core_catalog, core_gravity
    from hoplib.config import Spacecraft, WarmStartSettings

    m = catalog["M03"]
    st = WarmStartSettings.from_config(cfg["warmstart"])
    sc = Spacecraft.from_config(cfg["spacecraft"])
    P1 = np.array([-5.0, -8.0, 12.0])
    a = BezierCost(m.origin.position, m.target.position, 5400.0, gravity, shape, sc.u_max_kms2, OMEGA, st)
    b = BezierCost(m.origin.position, m.target.position, 5400.0, gravity, shape, sc.u_max_kms2, OMEGA,
                   dict(cfg["warmstart"], accel_unit="km/s^2"))
    ta, tb = a.terms(P1), b.terms(P1)
    assert a.n_nodes == cfg["warmstart"]["n_nodes"] + 1
    assert ta["clearance"] == tb["clearance"] > 0  # both endpoints sit on the surface
    assert ta["effort"] == pytest.approx(ACCEL_UNITS[a.accel_unit] ** 2 * tb["effort"], rel=1e-12)
    leg = WarmStartLeg(m.origin.position, m.target.position, 5400.0, OMEGA)
    assert jbo(P1, leg, gravity, shape, st, sc) == ta["j_bo"]
