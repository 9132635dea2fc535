"""Safety on the real shape: sites on the clearance shape, the clearance gradient, and the safe
formulation's audit gate checked by an independent dense re-propagation and brute-force distances."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import find_data
from scipy.integrate import solve_ivp

from hoplib.config import BodyParams, SCPSettings, Spacecraft
from hoplib.dynamics.propagation import hold_interpolate, rotating_acceleration
from hoplib.models.body import Shape, load_shape, mission_catalog
from hoplib.models.geometry import closest_points, project_site, signed_clearance
from hoplib.scp import HopModels, HopProblem, Reference, audit_hop, solve_hop
from hoplib.scp.settings import Formulation


def _brute_distance(shape: Shape, P: np.ndarray) -> np.ndarray:
    """Unsigned point-to-surface distance by brute force over every triangle (Ericson's regions in
    numpy, vectorized over the triangles): the independent reference."""
    tri = shape.vertices[shape.faces]
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    out = np.empty(len(P))
    ab, ac = b - a, c - a
    for i, p in enumerate(P):
        # barycentric projection, then clamp to the triangle by testing the three edges
        ap = p - a
        d00, d01, d11 = (ab * ab).sum(1), (ab * ac).sum(1), (ac * ac).sum(1)
        d20, d21 = (ap * ab).sum(1), (ap * ac).sum(1)
        den = d00 * d11 - d01 * d01
        v = (d11 * d20 - d01 * d21) / den
        w = (d00 * d21 - d01 * d20) / den
        inside = (v >= 0) & (w >= 0) & (v + w <= 1)
        q = a + v[:, None] * ab + w[:, None] * ac
        best = np.where(inside, np.linalg.norm(p - q, axis=1), np.inf)
        for s, e in ((a, b), (b, c), (c, a)):
            t = np.clip(((p - s) * (e - s)).sum(1) / ((e - s) ** 2).sum(1), 0.0, 1.0)
            best = np.minimum(best, np.linalg.norm(p - (s + t[:, None] * (e - s)), axis=1))
        out[i] = best.min()
    return out


@pytest.fixture(scope="module")
def fine() -> Shape:
    """The finest NEAR plate model, 22,540 plates."""
    return load_shape(find_data("eros022540.tab"))


def test_closest_points_and_gradient(fine):
    """Reference: brute-force distances over all 22,540 plates, and central finite differences of the
    exact signed clearance for the gradient."""
    rng = np.random.default_rng(11)
    P = fine.vertices[rng.integers(0, len(fine.vertices), 60)] + rng.normal(size=(60, 3)) * 0.15
    q, sd, grad = closest_points(fine, P)
    assert np.allclose(np.linalg.norm(P - q, axis=1), np.abs(sd), atol=1e-12)
    assert np.allclose(np.abs(sd), _brute_distance(fine, P), atol=1e-10)
    e = 1e-6
    E = np.eye(3) * e
    fd = np.stack([(signed_clearance(fine, P + E[i]) - signed_clearance(fine, P - E[i])) / (2 * e)
                   for i in range(3)], axis=1)
    assert np.percentile(np.linalg.norm(fd - grad, axis=1), 95) < 1e-6
    assert np.allclose(np.linalg.norm(grad, axis=1), 1.0)


def test_sites_projected_onto_clearance_shape(shape, fine, config):
    """Reference: the projected site lies on the fine surface (brute-force distance 0), no other
    surface point is nearer to the coarse vertex, and its normal is a unit vector within 45 degrees of
    the coarse vertex normal."""
    bp = BodyParams.from_config(config["body"])
    cat = mission_catalog(shape, config["sites_km"], config["missions"], bp.mu_km3_s2, bp.mean_radius_km)
    for site in (cat["M01"].origin, cat["M01"].target, cat["M13"].origin):
        p = project_site(fine, site, 0.25)
        assert _brute_distance(fine, p.position[None])[0] < 1e-9
        d = np.linalg.norm(p.position - site.position)
        assert abs(_brute_distance(fine, site.position[None])[0] - d) < 1e-9
        assert abs(np.linalg.norm(p.normal) - 1) < 1e-12 and p.normal @ site.normal > np.cos(np.radians(45))
    with pytest.raises(ValueError, match="normal_radius_km"):
        project_site(fine, site, 0.0)


@pytest.fixture(scope="module")
def safe_m13(shape, fine, config):
    """M13 (P5 -> P2) at 2.5 h, N = 300, straight line, safe formulation on the 22,540-plate shape."""
    from hoplib.models.gravity.polyhedron import PolyhedralGravity

    sc = Spacecraft.from_config(config["spacecraft"])
    st = SCPSettings.from_config({**config["scp"], "formulation": "safe"})
    bp = BodyParams.from_config(config["body"])
    m = mission_catalog(shape, config["sites_km"], config["missions"], bp.mu_km3_s2, bp.mean_radius_km)["M13"]
    o, t = project_site(fine, m.origin, st.site_normal_radius_km), project_site(fine, m.target, 0.25)
    n = 300
    sites = (o.position, o.normal, t.position, t.normal)
    prob = HopProblem.build(sites, 2.5 * 3600.0, n, sc, bp.omega_rad_s, "M13")
    grav = PolyhedralGravity(shape, bp.density_kg_m3)
    models = HopModels(grav, fine, fine, grav)
    sol = solve_hop(prob, Reference(np.linspace(o.position, t.position, n + 1), init="line"), models, st)
    return {"sol": sol, "prob": prob, "models": models, "st": st, "grav": grav, "bp": bp}


def test_safe_converged_means_safe_and_flyable(safe_m13, fine):
    """Reference: an independent dense re-flight (scipy DOP853, rtol 1e-10, 20 samples per interval, on
    the exact polyhedron) of the converged thrust history, its clearance by brute force on the
    22,540-plate surface for the samples nearest to it, outside the glide regions: >= d_safe - 1 m;
    terminal miss within 20 m and 20 mm/s."""
    sol, prob, st = safe_m13["sol"], safe_m13["prob"], safe_m13["st"]
    assert sol.converged and sol.formulation == "safe" and sol.audit["audit_ok"]
    grav, om = safe_m13["grav"], safe_m13["bp"].omega_rad_s
    uf = hold_interpolate(sol.t, sol.u)
    g, J = np.empty(3), np.empty((3, 3))

    def f(tt, x):
        grav.kernel(*grav.kernel_args, x[0], x[1], x[2], g, J)
        return np.concatenate([x[3:6], rotating_acceleration(x[:3], x[3:6], om) + g + uf(tt)])

    x = np.concatenate([sol.r[0], sol.v[0]])
    pts = []
    for k in range(len(sol.t) - 1):
        ts = np.linspace(sol.t[k], sol.t[k + 1], 21)
        y = solve_ivp(f, (ts[0], ts[-1]), x, method="DOP853", rtol=1e-10, atol=1e-13, t_eval=ts).y
        pts.append(y[:3, :-1].T)
        x = y[:, -1]
    assert np.linalg.norm(x[:3] - prob.rf) < 0.020 and np.linalg.norm(x[3:]) < 2e-5
    P = np.vstack(pts)
    cruise = (np.linalg.norm(P - prob.r0, axis=1) > st.glide_radius_km) & (
        np.linalg.norm(P - prob.rf, axis=1) > st.glide_radius_km)
    Pc = P[cruise]
    # candidates: the 200 samples nearest the surface by hoplib's distance, then measured by brute force
    near = np.argsort(signed_clearance(fine, Pc))[:200]
    dmin = _brute_distance(fine, Pc[near]).min()
    assert dmin >= st.d_safe_km - 0.001
    # this hop rides the limit: the audit's own figure agrees with the independent one to a metre
    a = sol.audit
    assert abs(min(a["audit_min_flown_cruise_km"], a["audit_min_nominal_cruise_km"]) - dmin) < 0.002


def test_audit_detects_a_violation(safe_m13, fine):
    """Reference: the same trajectory audited against the fine shape inflated by 3 % about its centroid
    (the surface moves out by 0.1-0.5 km, through the 50 m corridor) must fail on cruise clearance."""
    sol, prob = safe_m13["sol"], safe_m13["prob"]
    c = fine.centroid
    big = Shape((fine.vertices - c) * 1.03 + c, fine.faces)
    models = dataclasses.replace(safe_m13["models"], audit=big)
    aud = audit_hop(sol, prob, models, Formulation.from_settings(safe_m13["st"]))
    assert not aud.ok and "cruise clearance" in aud.reason and aud.min_flown_cruise_km < 0
