"""Spherical-harmonic gravity: the NEAR15A field of 433 Eros and the expansion of a uniform polyhedron.

Potential (positive, body-fixed frame, r, latitude phi, east longitude lambda)::

    U(r) = GM/r sum_{n>=0} sum_{m=0..n} (R/r)^n Pbar_nm(sin phi) (Cbar_nm cos m lambda + Sbar_nm sin m lambda)

with reference radius R and fully normalized associated Legendre functions
Pbar_nm = N_nm P_nm, N_nm = sqrt((2 - delta_m0)(2n + 1)(n - m)!/(n + m)!) (no Condon-Shortley phase), the
normalization of the NEAR15A file (label: "Coefficients Normalized: Yes").  The expansion converges only
outside the Brillouin sphere (the smallest origin-centred sphere enclosing the body): :class:`SHField`
refuses points inside its ``min_radius_km``.

Evaluation uses the Cunningham (1970) recursion of the solid harmonics V_nm, W_nm in Cartesian
coordinates (Montenbruck & Gill, *Satellite Orbits*, 2000, Sec. 3.2.4-3.2.5, Eqs. 3.29-3.33): no pole
singularity, stable for the low degrees here (normalization factors are applied to the coefficients, and
the factorial ratios stay within double range up to degree MAX_DEGREE).

Polyhedron coefficients: the body is split into signed tetrahedra (origin + face), and the regular solid
harmonics r^n P_nm(sin phi) {cos, sin} m lambda (homogeneous polynomials of degree n) are integrated over
each with a collapsed-coordinate (Duffy) Gauss-Legendre product rule exact for polynomials of degree
<= n_max; the signed sum is exact for any closed outward-oriented mesh (divergence theorem), so the only
error is round-off.  Coefficients are normalized with the polyhedron's own mass (Cbar_00 = 1); its GM is
returned beside them.

Units: km, s; GM km^3/s^2; accelerations km/s^2; density kg/m^3.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hoplib.models.body import G_KM3_KG_S2, Shape

__all__ = [
    "MAX_DEGREE",
    "SHFormatError",
    "SHField",
    "read_near15a",
    "normalization",
    "polyhedron_coefficients",
    "brillouin_radius_km",
    "sphere_points",
]

#: Largest degree this module evaluates ((n+m)!/(n-m)! stays far from overflow; Cunningham recursion stable).
MAX_DEGREE = 40


class SHFormatError(ValueError):
    """A spherical-harmonic coefficient file or label that is truncated, corrupt or inconsistent."""


def normalization(n: int, m: int) -> float:
    """N_nm = sqrt((2 - delta_m0)(2n + 1)(n - m)!/(n + m)!): unnormalized C_nm = N_nm Cbar_nm (-)."""
    if not 0 <= m <= n:
        raise ValueError(f"need 0 <= m <= n, got n={n}, m={m}")
    k = 1.0 if m == 0 else 2.0
    return math.sqrt(k * (2 * n + 1) * math.factorial(n - m) / math.factorial(n + m))


@dataclass(frozen=True)
class SHField:
    """A fully normalized spherical-harmonic gravity field.

    gm_km3_s2: GM, km^3/s^2;  ref_radius_km: R, km;  C, S: (L+1, L+1) fully normalized coefficients
    (index [n, m], zero above the diagonal);  C_sigma, S_sigma: formal 1-sigma uncertainties (same layout,
    zero where not given);  gm_sigma_km3_s2: 1-sigma of GM;  min_radius_km: evaluation is refused at
    r < min_radius_km (the Brillouin sphere, km; 0 = no check);  source: file or description.
    """

    gm_km3_s2: float
    ref_radius_km: float
    C: np.ndarray
    S: np.ndarray
    C_sigma: np.ndarray
    S_sigma: np.ndarray
    gm_sigma_km3_s2: float = 0.0
    min_radius_km: float = 0.0
    source: str = ""

    @property
    def degree(self) -> int:
        return int(self.C.shape[0] - 1)

    def truncated(self, degree: int) -> SHField:
        """The same field cut at ``degree`` (dimensionless count)."""
        if not 0 <= degree <= self.degree:
            raise ValueError(f"degree must be in 0..{self.degree}, got {degree}")
        d = degree + 1
        return SHField(self.gm_km3_s2, self.ref_radius_km, self.C[:d, :d].copy(), self.S[:d, :d].copy(),
                       self.C_sigma[:d, :d].copy(), self.S_sigma[:d, :d].copy(), self.gm_sigma_km3_s2,
                       self.min_radius_km, self.source)

    def with_min_radius(self, min_radius_km: float) -> SHField:
        """A copy refusing evaluation inside ``min_radius_km`` (km)."""
        if not (np.isfinite(min_radius_km) and min_radius_km >= 0):
            raise ValueError(f"min_radius_km must be finite and >= 0, got {min_radius_km}")
        return SHField(self.gm_km3_s2, self.ref_radius_km, self.C, self.S, self.C_sigma, self.S_sigma,
                       self.gm_sigma_km3_s2, float(min_radius_km), self.source)

    def center_of_mass_km(self) -> np.ndarray:
        """(3,) centre of mass implied by the degree-1 terms, km: sqrt(3) R (Cbar_11, Sbar_11, Cbar_10)."""
        if self.degree < 1:
            return np.zeros(3)
        k = math.sqrt(3.0) * self.ref_radius_km
        return k * np.array([self.C[1, 1], self.S[1, 1], self.C[1, 0]])

    def _points(self, P) -> np.ndarray:
        P = np.asarray(P, dtype=np.float64)
        if P.ndim == 1:
            P = P.reshape(1, -1)
        if P.ndim != 2 or P.shape[1] != 3:
            raise ValueError(f"points must have shape (n, 3) km, got {P.shape}")
        if not np.all(np.isfinite(P)):
            raise ValueError("points contain NaN or infinite coordinates")
        r = np.linalg.norm(P, axis=1)
        if np.any(r <= 0.0):
            raise ValueError("a point sits at the origin, where the expansion is singular")
        if self.min_radius_km > 0 and np.any(r < self.min_radius_km):
            raise ValueError(
                f"point at r = {float(r.min()):.4f} km lies inside the Brillouin sphere "
                f"(r = {self.min_radius_km:.4f} km), where the expansion of {self.source or 'this field'} "
                "diverges"
            )
        return P

    def _unnormalized(self, degree: int) -> tuple[np.ndarray, np.ndarray]:
        L = degree
        Cu = np.zeros((L + 1, L + 1))
        Su = np.zeros((L + 1, L + 1))
        for n in range(L + 1):
            for m in range(n + 1):
                k = normalization(n, m)
                Cu[n, m] = k * self.C[n, m]
                Su[n, m] = k * self.S[n, m]
        return Cu, Su

    def evaluate(self, P, degree: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(U (n,) km^2/s^2 positive, g = grad U (n,3) km/s^2) at P (n,3) km, summed to ``degree``
        (default: all).  Raises ValueError inside the Brillouin sphere."""
        P = self._points(P)
        L = self.degree if degree is None else int(degree)
        if not 0 <= L <= min(self.degree, MAX_DEGREE):
            raise ValueError(f"degree must be in 0..{min(self.degree, MAX_DEGREE)}, got {degree}")
        Cu, Su = self._unnormalized(L)
        R = self.ref_radius_km
        V, W = _cunningham(P, R, L + 1)
        gm = self.gm_km3_s2
        U = np.zeros(len(P))
        ax = np.zeros(len(P))
        ay = np.zeros(len(P))
        az = np.zeros(len(P))
        for n in range(L + 1):
            for m in range(n + 1):
                c, s = Cu[n, m], Su[n, m]
                if c == 0.0 and s == 0.0:
                    continue
                U += c * V[n, m] + s * W[n, m]
                if m == 0:
                    ax -= c * V[n + 1, 1]
                    ay -= c * W[n + 1, 1]
                else:
                    f = math.factorial(n - m + 2) / math.factorial(n - m)
                    ax += 0.5 * ((-c * V[n + 1, m + 1] - s * W[n + 1, m + 1])
                                 + f * (c * V[n + 1, m - 1] + s * W[n + 1, m - 1]))
                    ay += 0.5 * ((-c * W[n + 1, m + 1] + s * V[n + 1, m + 1])
                                 + f * (-c * W[n + 1, m - 1] + s * V[n + 1, m - 1]))
                az += (n - m + 1) * (-c * V[n + 1, m] - s * W[n + 1, m])
        g = np.stack([ax, ay, az], axis=1) * (gm / R**2)
        return U * (gm / R), g

    def acceleration(self, P, degree: int | None = None) -> np.ndarray:
        """g = grad U, (n,3) km/s^2, at P (n,3) km (outside the Brillouin sphere)."""
        return self.evaluate(P, degree)[1]

    def potential(self, P, degree: int | None = None) -> np.ndarray:
        """U, (n,) km^2/s^2 (positive), at P (n,3) km (outside the Brillouin sphere)."""
        return self.evaluate(P, degree)[0]


def _cunningham(P: np.ndarray, R: float, L: int) -> tuple[np.ndarray, np.ndarray]:
    """Exterior solid harmonics V_nm = (R/r)^(n+1) P_nm(sin phi) cos m lambda, W_nm (... sin), n, m <= L;
    arrays (L+2, L+2, npts), dimensionless (Montenbruck & Gill Eqs. 3.29-3.31)."""
    x, y, z = P[:, 0], P[:, 1], P[:, 2]
    r2 = x * x + y * y + z * z
    n_pts = len(P)
    V = np.zeros((L + 2, L + 2, n_pts))
    W = np.zeros((L + 2, L + 2, n_pts))
    xr, yr, zr, rr = x * R / r2, y * R / r2, z * R / r2, R * R / r2
    V[0, 0] = R / np.sqrt(r2)
    for m in range(L + 1):
        if m > 0:
            V[m, m] = (2 * m - 1) * (xr * V[m - 1, m - 1] - yr * W[m - 1, m - 1])
            W[m, m] = (2 * m - 1) * (xr * W[m - 1, m - 1] + yr * V[m - 1, m - 1])
        if m + 1 <= L:
            V[m + 1, m] = (2 * m + 1) * zr * V[m, m]
            W[m + 1, m] = (2 * m + 1) * zr * W[m, m]
        for n in range(m + 2, L + 1):
            V[n, m] = ((2 * n - 1) * zr * V[n - 1, m] - (n + m - 1) * rr * V[n - 2, m]) / (n - m)
            W[n, m] = ((2 * n - 1) * zr * W[n - 1, m] - (n + m - 1) * rr * W[n - 2, m]) / (n - m)
    return V, W


def _regular_harmonics(P: np.ndarray, R: float, L: int) -> tuple[np.ndarray, np.ndarray]:
    """Regular solid harmonics (r/R)^n P_nm(sin phi) {cos, sin} m lambda, (L+1, L+1, npts), dimensionless."""
    x, y, z = P[:, 0] / R, P[:, 1] / R, P[:, 2] / R
    r2 = x * x + y * y + z * z
    n_pts = len(P)
    V = np.zeros((L + 1, L + 1, n_pts))
    W = np.zeros((L + 1, L + 1, n_pts))
    V[0, 0] = 1.0
    for m in range(L + 1):
        if m > 0:
            V[m, m] = (2 * m - 1) * (x * V[m - 1, m - 1] - y * W[m - 1, m - 1])
            W[m, m] = (2 * m - 1) * (x * W[m - 1, m - 1] + y * V[m - 1, m - 1])
        if m + 1 <= L:
            V[m + 1, m] = (2 * m + 1) * z * V[m, m]
            W[m + 1, m] = (2 * m + 1) * z * W[m, m]
        for n in range(m + 2, L + 1):
            V[n, m] = ((2 * n - 1) * z * V[n - 1, m] - (n + m - 1) * r2 * V[n - 2, m]) / (n - m)
            W[n, m] = ((2 * n - 1) * z * W[n - 1, m] - (n + m - 1) * r2 * W[n - 2, m]) / (n - m)
    return V, W


def _tet_rule(degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Barycentric points (q^3, 3) (weights of corners 1..3; corner 0 gets the rest) and weights (q^3,)
    summing to 1 of a Duffy-collapsed Gauss-Legendre rule exact for polynomials of ``degree`` on a
    tetrahedron (the Jacobian (1-u)^2 (1-v) adds 3 to the degree)."""
    q = max(1, math.ceil((degree + 4) / 2))
    t, w = np.polynomial.legendre.leggauss(q)
    t = 0.5 * (t + 1.0)
    w = 0.5 * w
    u, v, s = np.meshgrid(t, t, t, indexing="ij")
    wu, wv, ws = np.meshgrid(w, w, w, indexing="ij")
    b1 = u
    b2 = v * (1.0 - u)
    b3 = s * (1.0 - u) * (1.0 - v)
    jac = (1.0 - u) ** 2 * (1.0 - v)
    bary = np.stack([b1.ravel(), b2.ravel(), b3.ravel()], axis=1)
    wt = (wu * wv * ws * jac).ravel() * 6.0  # reference tetrahedron volume 1/6 -> weights sum to 1
    return bary, wt


def polyhedron_coefficients(shape: Shape, degree: int, ref_radius_km: float, density_kg_m3: float = 2670.0,
                            chunk: int = 200_000) -> SHField:
    """Fully normalized SH coefficients (degree <= ``degree``) of the constant-density polyhedron ``shape``
    (km) about the frame origin, reference radius ``ref_radius_km`` (km), normalized with the body's own mass
    (Cbar_00 = 1); GM = G rho V (km^3/s^2) from ``density_kg_m3`` (kg/m^3).  Exact up to round-off."""
    if not 0 <= degree <= MAX_DEGREE:
        raise ValueError(f"degree must be in 0..{MAX_DEGREE}, got {degree}")
    if not (np.isfinite(ref_radius_km) and ref_radius_km > 0):
        raise ValueError(f"ref_radius_km must be finite and > 0, got {ref_radius_km}")
    if not (np.isfinite(density_kg_m3) and density_kg_m3 > 0):
        raise ValueError(f"density_kg_m3 must be finite and > 0, got {density_kg_m3}")
    fv = np.asarray(shape.face_vertices, np.float64)  # (nf, 3, 3)
    vol6 = np.einsum("ij,ij->i", fv[:, 0], np.cross(fv[:, 1], fv[:, 2]))  # signed 6 x tet volume
    volume = float(vol6.sum() / 6.0)
    if not volume > 0:
        raise ValueError(f"{shape.source or 'shape'}: non-positive volume {volume} km^3 (inward faces?)")
    bary, wt = _tet_rule(degree)
    L = degree
    acc_c = np.zeros((L + 1, L + 1))
    acc_s = np.zeros((L + 1, L + 1))
    per = max(1, chunk // len(wt))
    for i0 in range(0, len(fv), per):
        f = fv[i0:i0 + per]
        pts = np.einsum("qk,fkj->fqj", bary, f).reshape(-1, 3)  # origin corner contributes 0
        wq = (vol6[i0:i0 + per, None] / 6.0 * wt[None, :]).ravel()
        V, W = _regular_harmonics(pts, ref_radius_km, L)
        acc_c += V @ wq
        acc_s += W @ wq
    C = np.zeros((L + 1, L + 1))
    S = np.zeros((L + 1, L + 1))
    for n in range(L + 1):
        for m in range(n + 1):
            k = (1.0 if m == 0 else 2.0) * math.factorial(n - m) / math.factorial(n + m)
            nm = normalization(n, m)
            C[n, m] = k * acc_c[n, m] / volume / nm
            S[n, m] = k * acc_s[n, m] / volume / nm
    gm = G_KM3_KG_S2 * density_kg_m3 * 1e9 * volume
    z = np.zeros_like(C)
    return SHField(gm, float(ref_radius_km), C, S, z, z.copy(), 0.0, brillouin_radius_km(shape),
                   f"constant-density polyhedron {Path(shape.source).name or 'shape'} ({len(fv)} plates)")


def brillouin_radius_km(shape: Shape, origin=(0.0, 0.0, 0.0)) -> float:
    """Radius of the smallest sphere about ``origin`` (km) enclosing every vertex of ``shape``, km."""
    o = np.asarray(origin, np.float64).reshape(3)
    return float(np.max(np.linalg.norm(np.asarray(shape.vertices) - o, axis=1)))


def sphere_points(n: int, radius_km: float) -> np.ndarray:
    """(n, 3) near-uniform points (Fibonacci lattice) on the origin-centred sphere of radius_km (km)."""
    if n < 1:
        raise ValueError(f"need n >= 1 points, got {n}")
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    rho = np.sqrt(1.0 - z * z)
    phi = i * math.pi * (3.0 - math.sqrt(5.0))
    return radius_km * np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1)


# ------------------------------------------------------------------------------------------------ NEAR15A

_LBL_NUM = r"([-+]?\d+\.?\d*(?:[eEdD][-+]?\d+)?)"


def _label_value(text: str, pattern: str, what: str, path: Path) -> float:
    m = re.search(pattern, text)
    if not m:
        raise SHFormatError(f"{path}: label holds no {what}")
    return float(m.group(1).replace("D", "E").replace("d", "e"))


def _read_label(lbl: Path) -> dict:
    text = lbl.read_text(errors="replace")
    out = {
        "gm": _label_value(text, rf"Gravitational Constant, GM:\s*{_LBL_NUM}", "GM", lbl),
        "gm_sigma": _label_value(text, rf"GM:\s*[-+0-9.eEdD]+\s*km\^3/s\^2\s*\+/-\s*{_LBL_NUM}",
                                 "GM uncertainty", lbl),
        "radius": _label_value(text, rf"Reference Radius:\s*{_LBL_NUM}\s*km", "reference radius", lbl),
        "degree": int(_label_value(text, r"Degree:\s*(\d+)", "degree", lbl)),
    }
    if not re.search(r"Coefficients Normalized:\s*Yes", text):
        raise SHFormatError(f"{lbl}: label does not state 'Coefficients Normalized: Yes'")
    m = re.search(r"^\s*ROWS\s*=\s*(\d+)", text, re.M)
    out["rows"] = int(m.group(1)) if m else -1
    return out


def read_near15a(path: str | Path, label: str | Path | None = None) -> SHField:
    """Read a PDS SHA coefficient table (``n15acoeff.tab``: degree, order, Cbar, Sbar, sigma C, sigma S per
    row, fully normalized) and its label (``.lbl`` beside it unless given) for GM (km^3/s^2) and its
    sigma, the reference radius (km) and the degree.  Cbar_00 = 1 (not in the file).  Any corrupt or
    inconsistent input raises :class:`SHFormatError` naming the file and line."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"spherical-harmonic file not found: {path}")
    lbl = Path(label) if label is not None else path.with_suffix(".lbl")
    if not lbl.is_file():
        raise FileNotFoundError(f"label of {path.name} not found: {lbl} (GM and reference radius are in it)")
    meta = _read_label(lbl)
    L = meta["degree"]
    if not 1 <= L <= MAX_DEGREE:
        raise SHFormatError(f"{lbl}: degree {L} outside 1..{MAX_DEGREE}")
    if not (meta["gm"] > 0 and meta["radius"] > 0 and meta["gm_sigma"] >= 0):
        raise SHFormatError(f"{lbl}: GM {meta['gm']}, sigma {meta['gm_sigma']} and radius {meta['radius']} "
                            "must be positive")
    C = np.zeros((L + 1, L + 1))
    S = np.zeros((L + 1, L + 1))
    Cs = np.zeros((L + 1, L + 1))
    Ss = np.zeros((L + 1, L + 1))
    seen = np.zeros((L + 1, L + 1), bool)
    rows = 0
    for lineno, line in enumerate(path.read_text(errors="replace").splitlines(), start=1):
        if not line.strip():
            continue
        parts = line.split()
        try:
            if len(parts) != 6:
                raise ValueError
            n, m = int(parts[0]), int(parts[1])
            vals = [float(p.replace("D", "E").replace("d", "e")) for p in parts[2:]]
        except ValueError as exc:
            raise SHFormatError(f"{path}:{lineno}: expected 'degree order C S sigma_C sigma_S', "
                                f"got {line.strip()!r}") from exc
        if not (1 <= n <= L and 0 <= m <= n):
            raise SHFormatError(f"{path}:{lineno}: degree/order ({n}, {m}) outside 1..{L}, 0..n")
        if seen[n, m]:
            raise SHFormatError(f"{path}:{lineno}: coefficient ({n}, {m}) appears twice")
        if not all(np.isfinite(vals)) or vals[2] < 0 or vals[3] < 0:
            raise SHFormatError(f"{path}:{lineno}: non-finite value or negative sigma in {line.strip()!r}")
        seen[n, m] = True
        C[n, m], S[n, m], Cs[n, m], Ss[n, m] = vals
        rows += 1
    expected = (L + 1) * (L + 2) // 2 - 1
    if rows != expected:
        raise SHFormatError(f"{path}: {rows} coefficient rows, a degree-{L} field needs {expected} "
                            "(truncated or corrupt?)")
    if meta["rows"] >= 0 and meta["rows"] != rows:
        raise SHFormatError(f"{path}: label {lbl.name} declares {meta['rows']} rows, the file holds {rows}")
    C[0, 0] = 1.0
    return SHField(meta["gm"], meta["radius"], C, S, Cs, Ss, meta["gm_sigma"], 0.0, path.name)
