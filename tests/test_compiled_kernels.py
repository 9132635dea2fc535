"""Cached compiled specializations of the flight kernels (Monte Carlo, model error, open-loop replay).

Reference: the generic kernels, which take the gravity and surface kernels as arguments; each cached
specialization (kernels fixed as globals) must give the same numbers.  And the reason they exist: a
fresh process loads them from numba's on-disk cache instead of compiling (numba issue 6264: a
dispatcher in a signature changes the cache key in every process).
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from test_gravity_grid import cube

from hoplib.dynamics import tracker as tk
from hoplib.models.geometry import surface_index
from hoplib.models.gravity.grid.field import GravityGrid
from hoplib.models.gravity.polyhedron import PolyhedralGravity
from hoplib.studies.model_error import config as me_config
from hoplib.studies.model_error import truth as me_truth

OMEGA = 3.312e-4
RHO = 2670.0
SRC = Path(__file__).resolve().parents[1] / "src"


@pytest.fixture(scope="module")
def body():
    return cube(1.0)


@pytest.fixture(scope="module")
def exact(body):
    return PolyhedralGravity(body, RHO)


@pytest.fixture(scope="module")
def grid(exact):
    return GravityGrid.build(exact, 0.25, [2.5, 2.5, 2.5], coarse_factor=2, band_cells=1)


def _hover_flight(grav, runs=3, substeps=3):
    """A 10-node hover 1.5 km above the cube's +z face, the reference thrust cancelling gravity."""
    n = 10
    r = np.tile([0.2, -0.1, 2.5], (n + 1, 1))
    g, _ = grav.field(r)
    u = -g - mc_rot(r)
    ref = tk.Reference(t0_s=0.0, h_s=60.0, r=r, v=np.zeros_like(r), u=u, z=np.log(np.full(n + 1, 500.0)))
    st = tk.TrackerSettings.from_config({**_defaults(), "runs": runs, "substeps": substeps,
                                         "audit_threshold_km": 5.0})
    dr0, xi = tk.draw_dispersions("M01", 0, runs, n * substeps, st)
    return ref, tk.TrackingProblem(OMEGA, 1e-3, st, 0.0), dr0, xi


def mc_rot(r):
    from hoplib.dynamics.propagation import rotating_acceleration

    return rotating_acceleration(r, np.zeros_like(r), OMEGA)


def _defaults():
    from hoplib.config import schema_defaults

    return schema_defaults("montecarlo")


def _both(monkeypatch, grav, surface, key):
    """simulate() through the registered specialization, then through the generic kernel."""
    ref, prob, dr0, xi = _hover_flight(grav)
    compiled, calls = tk.COMPILED[key], []

    def counted(*args):
        calls.append(1)
        return compiled(*args)

    monkeypatch.setitem(tk.COMPILED, key, counted)
    fast = tk.simulate(ref, grav, prob, dr0, xi, surface)
    assert calls == [1]  # the specialization flew the runs
    monkeypatch.delitem(tk.COMPILED, key)
    slow = tk.simulate(ref, grav, prob, dr0, xi, surface)
    return fast, slow


def _same(a, b):
    for k in ("r_end", "v_end", "min_clearance_m", "sat_frac"):
        np.testing.assert_allclose(a[k], b[k], rtol=1e-13, atol=1e-13)
    assert np.all(np.isfinite(a["min_clearance_m"]))  # the audit ran


def test_monte_carlo_on_grid_and_polyhedron_equals_generic(monkeypatch, body, exact, grid):
    from hoplib.models.geometry import bounded_kernel
    from hoplib.models.gravity.grid.kernels import grid_point
    from hoplib.models.gravity.polyhedron import point_field

    surf = surface_index(body)
    _same(*_both(monkeypatch, grid, surf, (grid_point, bounded_kernel)))
    _same(*_both(monkeypatch, exact, surf, (point_field, bounded_kernel)))


def test_truth_fields_on_grid_equal_generic(monkeypatch, body, exact, grid):
    """The model error's truth fields on the grid design (tube and exact shape difference): the
    specialized kernels equal the generic ones point by point, and the Monte Carlo flies them."""
    from hoplib.models.geometry import bounded_kernel
    from hoplib.models.gravity.grid.kernels import grid_point

    other = cube(1.05)
    model = me_config.TruthModel("bigger", None, 1.02, (0.01, 0.0, 0.0))
    truth = me_truth.build_truth(model, body, exact, RHO)
    truth = me_truth.ResolvedTruth(truth.model, truth.density_scale, truth.com_offset_km,
                                   PolyhedralGravity(other, RHO), exact)
    ref, prob, dr0, xi = _hover_flight(grid)
    tube = me_truth.reference_tube(truth, ref, 2)
    P = np.array([[0.3, 0.2, 2.4], [1.9, -0.4, 0.1], [-0.2, 2.2, -0.5]])
    for exact_diff, generic in ((False, me_truth._truth_tube), (True, me_truth._truth_exact)):
        tg = me_truth.truth_gravity(truth, grid, OMEGA, None if exact_diff else tube, exact=exact_diff)
        assert tg.kernel is not generic  # the specialization was chosen
        args = list(tg.kernel_args)
        if exact_diff:  # generic: (common, k2, args2, k1, args1, design kernel, design args)
            gen_args = (*args[:5], exact.kernel, *args[5:11], exact.kernel, *args[11:17], grid_point,
                        *args[17:])
        else:  # generic: (common, P, D, DJ, design kernel, design args)
            gen_args = (*args[:8], grid_point, *args[8:])
        gen = me_truth.TruthGravity(generic, gen_args)
        np.testing.assert_allclose(tg.field(P)[0], gen.field(P)[0], rtol=1e-14, atol=1e-20)
        surf = surface_index(body)
        key = (tg.kernel, bounded_kernel)
        compiled, calls = tk.COMPILED[key], []
        monkeypatch.setitem(tk.COMPILED, key, lambda *a, c=compiled, n=calls: (n.append(1), c(*a)))
        fast = tk.simulate(ref, tg, prob, dr0, xi, surf)
        assert calls == [1]
        # the flight itself is fly_one as in the grid test above (checked there against the generic
        # kernel); here the specialization must fly the truth field: a 2 % denser body pulls harder
        nominal = tk.simulate(ref, grid, prob, dr0, xi, surf)
        assert np.all(np.isfinite(fast["min_clearance_m"]))
        assert not np.allclose(fast["r_end"], nominal["r_end"], rtol=0, atol=1e-9)


def test_a_fresh_process_loads_the_specializations_from_the_cache(body, exact, grid):
    """After one in-process call has compiled (and cached) them, a new interpreter must find the
    Monte Carlo and replay specializations in numba's cache (the model error's open loop on exact truth
    gravity among them): no compilation."""
    from hoplib.dynamics.propagation import Propagation, propagate

    ref, prob, dr0, xi = _hover_flight(grid)
    surf = surface_index(body)
    tk.simulate(ref, grid, prob, dr0, xi, surf)
    truth = me_truth.build_truth(me_config.TruthModel("t", None, 1.02, (0.01, 0.0, 0.0)), body, exact, RHO)
    for g in (exact, me_truth.exact_truth_gravity(truth, OMEGA)):
        propagate(ref.r[0], np.zeros(3), 500.0, np.linspace(0, 60, 3), np.zeros((3, 3)), g,
                  Propagation(OMEGA, 2.157))
    code = textwrap.dedent(f"""
        import numpy as np, sys
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        from test_compiled_kernels import _hover_flight, cube, RHO, OMEGA
        from hoplib.models.geometry import surface_index
        from hoplib.models.gravity.polyhedron import PolyhedralGravity
        from hoplib.models.gravity.grid.field import GravityGrid
        from hoplib.dynamics import tracker as tk
        from hoplib.studies import montecarlo as mc
        from hoplib.dynamics import propagation as dynamics
        body = cube(1.0)
        exact = PolyhedralGravity(body, RHO)
        grid = GravityGrid.build(exact, 0.25, [2.5, 2.5, 2.5], coarse_factor=2, band_cells=1)
        ref, prob, dr0, xi = _hover_flight(grid)
        tk.simulate(ref, grid, prob, dr0, xi, surface_index(body))
        from hoplib.studies.model_error import config as me_config, truth as me_truth
        model = me_config.TruthModel("t", None, 1.02, (0.01, 0.0, 0.0))
        truth = me_truth.build_truth(model, body, exact, RHO)
        for g in (exact, me_truth.exact_truth_gravity(truth, OMEGA)):
            dynamics.propagate(ref.r[0], np.zeros(3), 500.0, np.linspace(0, 60, 3), np.zeros((3, 3)), g,
                               dynamics.Propagation(OMEGA, 2.157))
        for f in (tk.tracker_grid_surface, dynamics._propagate_polyhedron,
                  me_truth._propagate_truth_polyhedron):
            print(sum(f.stats.cache_hits.values()), sum(f.stats.cache_misses.values()))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={**__import__("os").environ, "PYTHONPATH": str(SRC)})
    counts = [tuple(map(int, line.split())) for line in out.stdout.strip().splitlines()]
    assert counts == [(1, 0), (1, 0), (1, 0)], out.stdout + out.stderr
