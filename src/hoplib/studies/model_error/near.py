"""The gravity comparison beside the model-error study: the polyhedron's spherical-harmonic coefficients
and accelerations against the NEAR15A field.  Units: km, s; km/s^2."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hoplib.models.body import G_KM3_KG_S2

__all__ = ["gravity_comparison", "write_gravity_tables"]


def gravity_comparison(
    shapes: dict, near15a, density_kg_m3: float, degree: int, radius_factors, n_points: int
) -> tuple:
    """Constant-density polyhedra (``shapes``: label -> Shape, km) against NEAR15A (SHField).

    Returns (coefficients DataFrame: n, m and per polyhedron Cbar, Sbar beside NEAR15A's with its formal
    sigmas and the differences in sigmas, degree <= ``degree``; accelerations DataFrame: per polyhedron and
    radius (``radius_factors`` x the Brillouin radius of all shapes, km) the RMS and max over ``n_points``
    sphere points of |g_poly - g_NEAR15A| (km/s^2, and relative to the RMS |g|), with the polyhedron at
    ``density_kg_m3`` and with its GM scaled to NEAR15A's; info dict: Brillouin radius km, GMs, centroids)."""
    import pandas as pd

    from hoplib.models.gravity.sh import brillouin_radius_km, polyhedron_coefficients

    R = near15a.ref_radius_km
    rb = max(brillouin_radius_km(s) for s in shapes.values())
    near = near15a.with_min_radius(rb)
    coefs = {k: polyhedron_coefficients(s, degree, R, density_kg_m3) for k, s in shapes.items()}
    rows = []
    for n in range(degree + 1):
        for m in range(n + 1):
            row = {
                "n": n,
                "m": m,
                "C_near15a": near.C[n, m],
                "C_sigma": near.C_sigma[n, m],
                "S_near15a": near.S[n, m],
                "S_sigma": near.S_sigma[n, m],
            }
            for k, f in coefs.items():
                row[f"C_{k}"] = f.C[n, m]
                row[f"S_{k}"] = f.S[n, m]
                for q, sig in (("C", near.C_sigma[n, m]), ("S", near.S_sigma[n, m])):
                    diff = getattr(f, q)[n, m] - getattr(near, q)[n, m]
                    row[f"d{q}_{k}_sigmas"] = diff / sig if sig > 0 else float("nan")
            rows.append(row)
    acc = _acceleration_rows(shapes, near, density_kg_m3, rb, radius_factors, n_points)
    info = {
        "brillouin_radius_km": rb,
        "ref_radius_km": R,
        "gm_near15a_km3_s2": near.gm_km3_s2,
        "gm_sigma_near15a_km3_s2": near.gm_sigma_km3_s2,
        "polyhedra": {
            k: {
                "gm_km3_s2": coefs[k].gm_km3_s2,
                "volume_km3": float(s.volume),
                "plates": int(len(s.faces)),
                "brillouin_radius_km": brillouin_radius_km(s),
                "centroid_km": [float(x) for x in s.centroid],
                "density_for_near15a_gm_kg_m3": near.gm_km3_s2 / (G_KM3_KG_S2 * 1e9 * s.volume),
            }
            for k, s in shapes.items()
        },
    }
    return pd.DataFrame(rows), pd.DataFrame(acc), info


def _dg_row(k: str, label: str, fac: float, rb: float, g, g_ref, grms: float) -> dict:
    d = np.linalg.norm(g - g_ref, axis=1)
    rms = float(np.sqrt(np.mean(d * d)))
    return {
        "polyhedron": k,
        "scaling": label,
        "radius_km": float(fac) * rb,
        "radius_over_brillouin": float(fac),
        "rms_dg_kms2": rms,
        "max_dg_kms2": float(d.max()),
        "rms_dg_rel": rms / grms,
        "max_dg_rel": float(d.max()) / grms,
        "rms_g_kms2": grms,
    }


def _acceleration_rows(shapes: dict, near, density_kg_m3: float, rb: float, radius_factors, n_points: int):
    """Rows of |g_poly - g_NEAR15A| per shape and radius (km/s^2), at the design density and GM-matched, and
    for the coarsest shape the truncation error of its own degree-L expansion (L = NEAR15A's degree) against
    its exact gravity: how much of the difference near the Brillouin sphere is truncation alone."""
    from hoplib.models.gravity.polyhedron import PolyhedralGravity
    from hoplib.models.gravity.sh import polyhedron_coefficients, sphere_points

    coarse = min(shapes, key=lambda k: len(shapes[k].faces))
    own = polyhedron_coefficients(shapes[coarse], near.degree, near.ref_radius_km, density_kg_m3)
    own = own.with_min_radius(rb)
    rows = []
    for fac in radius_factors:
        P = sphere_points(int(n_points), float(fac) * rb)
        gn = near.acceleration(P)
        grms = float(np.sqrt(np.mean(np.sum(gn * gn, axis=1))))
        for k, s in shapes.items():
            gp = PolyhedralGravity(s, density_kg_m3).acceleration(P)
            mu = G_KM3_KG_S2 * density_kg_m3 * 1e9 * s.volume
            rows.append(_dg_row(k, "density", fac, rb, gp, gn, grms))
            rows.append(_dg_row(k, "gm_matched", fac, rb, gp * near.gm_km3_s2 / mu, gn, grms))
            if k == coarse:
                rows.append(
                    _dg_row(k, f"own_degree{near.degree}_vs_exact", fac, rb, own.acceleration(P), gp, grms)
                )
    return rows


def write_gravity_tables(coef, acc, info: dict, out_coef, out_acc, tables_dir) -> None:
    """Workflow step: the Parquet tables ``out_coef``, ``out_acc`` and gravity_vs_near15a.{md,csv}
    (coefficients) with gravity_vs_near15a_accel.{md,csv} (acceleration differences), from
    :func:`gravity_comparison`."""
    from hoplib.io import write_parquet
    from hoplib.studies import write_table

    cu = {c: "1" for c in coef.columns}
    cu.update({"n": "1", "m": "1"})
    write_parquet(coef, out_coef, info, cu)
    au = {
        c: (
            "km/s^2"
            if c.endswith("kms2")
            else "km"
            if c == "radius_km"
            else "1"
            if c not in ("polyhedron", "scaling")
            else ""
        )
        for c in acc.columns
    }
    write_parquet(acc, out_acc, info, au)
    td = Path(tables_dir)
    write_table(
        acc,
        td / "gravity_vs_near15a_accel",
        title="Acceleration of the constant-density polyhedra minus NEAR15A (degree 15) on spheres",
    )
    write_table(coef, td / "gravity_vs_near15a", title="coefficients")
    rb = info["brillouin_radius_km"]
    lines = [
        "# Constant-density polyhedron against the measured NEAR15A field",
        "",
        f"Brillouin sphere (smallest origin-centred sphere enclosing the shapes): r = {rb:.3f} km; NEAR15A "
        f"(reference radius {info['ref_radius_km']:g} km) is evaluated only outside it (the expansion "
        "diverges inside).  Coefficients are fully normalized, reference radius and origin of NEAR15A, "
        "each polyhedron normalized with its own mass (Cbar_00 = 1); dX_sigmas = (polyhedron - NEAR15A) "
        "/ formal sigma.",
        "",
        f"NEAR15A GM = {info['gm_near15a_km3_s2']:.11e} +/- {info['gm_sigma_near15a_km3_s2']:.3e} km^3/s^2.",
        "",
        "| polyhedron | plates | volume km^3 | GM km^3/s^2 | GM / GM_NEAR15A | density matching NEAR15A "
        "GM kg/m^3 | centroid (centre of mass) km | Brillouin radius km |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for k, p in info["polyhedra"].items():
        c = ", ".join(f"{x:+.4f}" for x in p["centroid_km"])
        lines.append(
            f"| {k} | {p['plates']} | {p['volume_km3']:.2f} | {p['gm_km3_s2']:.6e} | "
            f"{p['gm_km3_s2'] / info['gm_near15a_km3_s2']:.5f} | {p['density_for_near15a_gm_kg_m3']:.1f} | "
            f"({c}) | {p['brillouin_radius_km']:.3f} |"
        )
    lines += [
        "",
        "NEAR15A's degree-1 terms are zero (the frame origin is the centre of mass); the polyhedra's "
        "centroids above are the centre-of-mass offsets a constant density implies.",
        "",
        "## Coefficients, degree <= " + str(int(coef["n"].max())),
        "",
    ]
    body = (td / "gravity_vs_near15a.md").read_text().split("\n", 2)[2]
    acc_md = (td / "gravity_vs_near15a_accel.md").read_text().split("\n", 2)[2]
    lines += [
        body.rstrip(),
        "",
        "## Acceleration differences |g_polyhedron - g_NEAR15A| on spheres outside the Brillouin sphere",
        "",
        "RMS and max over the sphere points; rel = divided by the RMS |g| of "
        "NEAR15A on that sphere; scaling 'density' = polyhedron at the design density, 'gm_matched' = "
        "its GM scaled to NEAR15A's (the shape-only difference), 'own_degreeL_vs_exact' = the polyhedron's "
        "own expansion cut at NEAR15A's degree against its exact gravity (the part that is truncation).",
        "",
        acc_md.rstrip(),
        "",
    ]
    tmp = td / ".gravity_vs_near15a.md.tmp"
    tmp.write_text("\n".join(lines))
    tmp.replace(td / "gravity_vs_near15a.md")
