"""hoplib.tour: the order search against brute-force enumeration on random cost matrices (every K-best
list, every bound), the bounds' admissibility against the exact completion cost, the time-budget choice
against brute force over every combination, and the chained-mass bookkeeping against the rocket equation
(Tsiolkovsky: m_end = m_start exp(-dv / v_ex)) on an analytic stand-in for the SCP."""

from __future__ import annotations

import itertools
import math
from types import SimpleNamespace

import numpy as np
import pytest

from hoplib.tour.chain import (
    ChainResult,
    LegResult,
    TrajectoryReference,
    chain_order,
    check_chain,
    plan_orders,
)
from hoplib.tour.search import (
    TourError,
    brute_force_orders,
    budget_choice,
    completion_table,
    k_best_orders,
    min_in_bound,
    order_cost,
)

BOUNDS = ("held_karp", "min_in", "none")


def _random_cost(n: int, seed: int, ties: bool = False) -> np.ndarray:
    rng = np.random.default_rng(seed)
    c = rng.uniform(0.5, 2.5, (n, n))
    if ties:  # coarse values: many orders share a cost
        c = np.round(c * 2) / 2
    np.fill_diagonal(c, 0.0)
    return c


@pytest.mark.parametrize("bound", BOUNDS)
@pytest.mark.parametrize("n", [2, 3, 4, 5, 6, 7])
def test_k_best_matches_brute_force(n, bound):
    for seed in range(4):
        for ties in (False, True):
            c = _random_cost(n, 100 * n + seed, ties)
            start = seed % n
            ref = brute_force_orders(c, start)
            assert len(ref) == math.factorial(n - 1)
            for k in (1, 3, 10):
                res = k_best_orders(c, start, k, bound)
                kk = min(k, len(ref))
                assert len(res.orders) == kk
                np.testing.assert_allclose([o[0] for o in res.orders], [o[0] for o in ref[:kk]], atol=1e-12)
                for cost, order in res.orders:  # each order is a real visiting order with that cost
                    assert order[0] == start and sorted(order) == list(range(n))
                    assert order_cost(c, order) == pytest.approx(cost, abs=1e-12)


def test_prune_never_drops_the_optimum_and_prunes():
    """The best order of the bounded searches is the enumerated optimum; the bounds cut most nodes."""
    for seed in range(10):
        c = _random_cost(8, seed)
        best = min(order_cost(c, (0, *p)) for p in itertools.permutations(range(1, 8)))
        full = k_best_orders(c, 0, 1, "none")
        for bound in ("held_karp", "min_in"):
            r = k_best_orders(c, 0, 1, bound)
            assert r.orders[0][0] == pytest.approx(best, abs=1e-12)
            assert r.pruned > 0 and r.expanded < full.expanded
        assert full.orders[0][0] == pytest.approx(best, abs=1e-12)


def test_bounds_are_admissible():
    """Both lower bounds never exceed the exact cheapest completion (brute force over the unvisited)."""
    rng = np.random.default_rng(7)
    for _ in range(200):
        n = int(rng.integers(3, 8))
        c = _random_cost(n, int(rng.integers(1_000_000)))
        start = 0
        table = completion_table(c, start)
        j = int(rng.integers(0, n))
        rest = [u for u in range(n) if u not in (start, j)]
        unv = [u for u in rest if rng.random() < 0.6]
        exact = min((order_cost(c, (j, *p)) for p in itertools.permutations(unv)), default=0.0)
        mask = sum(1 << u for u in unv)
        assert table[mask, j] == pytest.approx(exact, abs=1e-12)
        assert min_in_bound(c, j, unv) <= exact + 1e-12


def test_completion_table_gives_the_optimum():
    for n in (3, 5, 7):
        c = _random_cost(n, n)
        h = completion_table(c, 1)
        full = sum(1 << u for u in range(n) if u != 1)
        assert h[full, 1] == pytest.approx(brute_force_orders(c, 1)[0][0], abs=1e-12)


@pytest.mark.parametrize(
    "cost, start, msg",
    [
        (np.zeros((1, 1)), 0, "square"),
        (np.zeros((2, 3)), 0, "square"),
        (np.ones((3, 3)), 5, "start index 5"),
        (np.array([[0, -1.0], [1, 0]]), 0, "non-negative"),
        (np.array([[0, np.nan], [1, 0]]), 0, "finite"),
    ],
)
def test_bad_cost_matrix(cost, start, msg):
    with pytest.raises(TourError, match=msg):
        k_best_orders(cost, start)


def test_bad_search_arguments():
    with pytest.raises(TourError, match="bound"):
        k_best_orders(np.ones((3, 3)), 0, 1, "greedy")
    with pytest.raises(TourError, match="positive number of orders"):
        k_best_orders(np.ones((3, 3)), 0, 0)


def test_plan_orders_adds_reference_order_and_checks_start():
    c = _random_cost(4, 3)
    names = ["P1", "P2", "P3", "P4"]
    brute = brute_force_orders(c, 0)
    worst = tuple(names[i] for i in brute[-1][1])
    res, picked = plan_orders(names, "P1", c, 2, [worst, ("P2", "P1", "P3", "P4"), ("P1", "P2")])
    assert [p[0] for p in picked] == [1, 2, 0]  # the two best, then the reference (rank 0); others skipped
    assert picked[2][2] == worst and picked[2][1] == pytest.approx(brute[-1][0])
    with pytest.raises(TourError, match="start site 'P9'"):
        plan_orders(names, "P9", c, 1)


# ------------------------------------------------------------------------------------ time budget
def test_budget_choice_matches_brute_force():
    rng = np.random.default_rng(3)
    for _ in range(100):
        n_legs = int(rng.integers(1, 5))
        opts = [[(float(t), float(rng.uniform(0.5, 3.0))) for t in sorted(rng.choice(np.arange(1, 10) * 0.5,
                 size=int(rng.integers(1, 5)), replace=False))] for _ in range(n_legs)]
        budget = float(rng.uniform(0.5, 12.0))
        feas = [p for p in itertools.product(*[range(len(o)) for o in opts])
                if sum(opts[i][j][0] for i, j in enumerate(p)) <= budget + 1e-9]
        if not feas:
            with pytest.raises(TourError, match="shorter than the fastest tour"):
                budget_choice(opts, budget)
            continue
        best = min(sum(opts[i][j][1] for i, j in enumerate(p)) for p in feas)
        pick = budget_choice(opts, budget)
        assert sum(opts[i][j][0] for i, j in enumerate(pick)) <= budget + 1e-9
        assert sum(opts[i][j][1] for i, j in enumerate(pick)) == pytest.approx(best, abs=1e-12)


# ------------------------------------------------------------------------------------ mass chain
V_EX = 2.157  # km/s (Isp 220 s)


class RocketLegs:
    """Stand-in for the SCP: hop a -> b at t_f burns dv(a, b, t_f) = base / t_f + 0.002 t_f km/s, so
    m_end = m_start exp(-dv / v_ex); t_f grid 1.5, 2.0, 3.0, 4.0 h; one grid point may fail."""

    m_dry_kg = 220.0

    def __init__(self, fail: tuple[str, str, float] | None = None, m0_noise: float = 0.0) -> None:
        self.grid = (1.5, 2.0, 3.0, 4.0)
        self.fail = fail
        self.m0_noise = m0_noise  # the SCP's m_0 = m_wet e^{z_0} carries solver noise
        self.calls: list[tuple[str, str, float]] = []

    def dv(self, a: str, b: str, tf_h: float) -> float:
        base = 0.01 + 0.003 * (sum(map(ord, a + 2 * b)) % 7)
        return base / tf_h + 0.002 * tf_h

    def _sol(self, a: str, b: str, m0: float, tf_h: float) -> SimpleNamespace:
        mf = m0 * math.exp(-self.dv(a, b, tf_h) / V_EX)
        ok = (a, b, tf_h) != self.fail
        m = np.array([m0 + self.m0_noise, (m0 + mf) / 2, mf])
        return SimpleNamespace(tf_s=tf_h * 3600, m=m, converged=ok,
                               status="converged" if ok else "max_iterations", iterations=3,
                               min_clearance_cruise_km=0.05, fuel_kg=m0 - mf)

    def sweep(self, a, b, m_start_kg):
        self.calls.append((a, b, m_start_kg))
        return [self._sol(a, b, m_start_kg, t) for t in self.grid]

    def resolve(self, a, b, m_start_kg, tf_h, start):
        return self._sol(a, b, m_start_kg, tf_h)


def test_chain_masses_follow_the_rocket_equation():
    from hoplib.mission.selection import select_utopia

    legs = RocketLegs(fail=("P2", "P3", 4.0))
    order = ("P1", "P2", "P3", "P4")
    ch = chain_order(order, legs, 250.0)
    check_chain(ch)
    m = 250.0
    for leg, (a, b) in zip(ch.legs, itertools.pairwise(order), strict=True):
        assert leg.m_start_kg == m  # exactly the previous leg's final mass
        ok = [t for t in legs.grid if (a, b, t) != legs.fail]
        mf = [m * math.exp(-legs.dv(a, b, t) / V_EX) for t in ok]
        # the utopia rule at this leg's start mass
        tf = ok[select_utopia(ok, mf, [True] * len(ok), m, 220.0).index]
        assert leg.tf_h == pytest.approx(tf)
        m = m * math.exp(-legs.dv(a, b, tf) / V_EX)
        assert leg.m_end_kg == pytest.approx(m, rel=1e-14)
    assert ch.fuel_kg == pytest.approx(250.0 - m, rel=1e-12)
    assert ch.fuel_kg == pytest.approx(sum(leg.fuel_kg for leg in ch.legs), rel=1e-12)
    assert [c[2] for c in legs.calls] == [250.0, ch.legs[0].m_end_kg, ch.legs[1].m_end_kg]


def test_chain_under_time_budget_is_optimal_and_consistent():
    legs = RocketLegs()
    order = ("P1", "P2", "P3")
    for budget in (3.0, 4.0, 5.5, 8.0):
        ch = chain_order(order, legs, 250.0, budget)
        check_chain(ch)
        assert ch.tf_total_h <= budget + 1e-9
        best = math.inf
        for t1, t2 in itertools.product(legs.grid, repeat=2):
            if t1 + t2 <= budget + 1e-9:
                mf = 250.0 * math.exp(-(legs.dv("P1", "P2", t1) + legs.dv("P2", "P3", t2)) / V_EX)
                best = min(best, 250.0 - mf)
        assert ch.fuel_kg == pytest.approx(best, rel=1e-12)
    with pytest.raises(TourError, match="shorter than the fastest tour"):
        chain_order(order, legs, 250.0, 2.0)


def test_budget_resolves_only_legs_whose_start_mass_changed():
    """A leg is re-solved exactly when an earlier leg's t_f moved off its utopia choice (start-mass noise
    of the solutions, 1e-9 kg here, does not count)."""
    legs = RocketLegs(m0_noise=1e-9)
    order = ("P1", "P2", "P3", "P4")
    free = chain_order(order, legs, 250.0)
    for budget in (4.5, 6.0, 7.5, 9.0, 12.0):
        ch = chain_order(order, legs, 250.0, budget)
        moved = False
        for leg, ref in zip(ch.legs, free.legs, strict=True):
            assert leg.resolved == moved
            moved = moved or leg.tf_h != ref.tf_h


def test_check_chain_rejects_broken_chains():
    def leg(m0, m1):
        return LegResult("A", "B", 1.0, m0, m1, m0 - m1, 0.1, True, "converged", 2)

    check_chain(ChainResult(("A", "B", "C"), [leg(250.0, 249.0), leg(249.0, 248.5)], 250.0))
    with pytest.raises(TourError, match="leg 2 starts at 249.1 kg"):
        check_chain(ChainResult(("A", "B", "C"), [leg(250.0, 249.0), leg(249.1, 248.5)], 250.0))
    bad = leg(250.0, 249.0)
    bad.fuel_kg = 0.5
    with pytest.raises(TourError, match="fuel"):
        check_chain(ChainResult(("A", "B"), [bad], 250.0))


def test_empty_tank_is_refused():
    legs = RocketLegs()
    with pytest.raises(TourError, match="tank is empty"):
        chain_order(("P1", "P2"), legs, 220.0)


def test_trajectory_reference_resamples_a_uniform_line():
    """A straight line flown at constant velocity: resampled positions and velocities are exact."""
    a, b, tf = np.array([1.0, 2.0, 3.0]), np.array([4.0, -2.0, 3.5]), 5400.0
    r = a + (b - a) * np.linspace(0, 1, 31)[:, None]
    rr, vv = TrajectoryReference(r, tf).reference(101)
    np.testing.assert_allclose(rr, a + (b - a) * np.linspace(0, 1, 101)[:, None], atol=1e-12)
    np.testing.assert_allclose(vv, np.broadcast_to((b - a) / tf, (101, 3)), atol=1e-14)


# ------------------------------------------------------------------------------------------- CLI
def _small_config(tmp_path):
    """The paper config with N = 40, a 3-point t_f grid, straight-line warm starts and the paper's
    formulation (constraints on the 1708-plate mesh): seconds instead of minutes."""
    import yaml

    from hoplib.config import DEFAULT_CONFIG

    cfg = yaml.safe_load(DEFAULT_CONFIG.read_text())
    cfg["scp"].update(n_intervals=40, gravity_source="exact", formulation="paper")
    cfg["warmstart"]["n_nodes"] = 40
    cfg["tf_grid_h"] = [1.5, 2.0, 4.0]
    cfg["tour"].update(k=2, init="line")
    cp = tmp_path / "c.yaml"
    cp.write_text(yaml.safe_dump(cfg))
    return cp


@pytest.mark.parametrize(
    "argv, msg",
    [
        (["tour", "P1", "Q7", "-o", "out"], "'Q7' is neither a configured site"),
        (["tour", "P1", "P3", "--budget", "-1", "-o", "out"], "--budget must be positive hours"),
        (["tour", "P1", "P3", "--k", "0", "-o", "out"], "--k must be a positive number"),
    ],
)
def test_tour_cli_bad_input_exits_2(argv, msg, tmp_path, monkeypatch, capsys):
    from hoplib.cli import main

    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2 and msg in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_tour_cli_output_must_be_a_folder(tmp_path, capsys):
    from hoplib.cli import main

    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(SystemExit) as e:
        main(["tour", "P1", "P3", "-o", str(f)])
    assert e.value.code == 2 and "is not a folder" in capsys.readouterr().err


def test_tour_cli_three_sites_chained_masses(tmp_path, data_dir, monkeypatch, capsys):
    """``hoplib tour P1 P3 P5 --start P1`` with every hop computed on the fly (N = 40): the legs chain
    (leg 1 at m_wet, each next leg at the previous final mass, total fuel = m_wet - m_final), each leg's
    trajectory starts at its start mass, the order costs are the summed hop costs, and the report exists."""
    from hoplib.cli import main
    from hoplib.io import read_parquet, read_units

    cp = _small_config(tmp_path)
    monkeypatch.setenv("HOPLIB_DATA_DIR", str(data_dir))
    monkeypatch.chdir(tmp_path)
    rc = main(["tour", "P1", "P3", "P5", "--start", "P1", "-o", str(tmp_path / "tour"), "--config", str(cp)])
    text = capsys.readouterr().out
    tour, md = read_parquet(tmp_path / "tour" / "tour.parquet")
    hops, _ = read_parquet(tmp_path / "tour" / "hops.parquet")
    legs, _ = read_parquet(tmp_path / "tour" / "legs.parquet")
    assert read_units(tmp_path / "tour" / "tour.parquet")["m_start_kg"] == "kg"
    assert len(hops) == 6 and set(hops["source"]) == {"computed"}
    cost = {(r.origin, r.target): r.fuel_kg for r in hops.itertuples()}
    assert set(tour["order"]) == {"P1-P3-P5", "P1-P5-P3"}  # k = 2: both orders of 3 sites from P1
    for order, g in tour.groupby("order"):
        g = g.sort_values("leg")
        sites = order.split("-")
        assert list(g["origin"]) == sites[:-1] and list(g["target"]) == sites[1:]
        assert g["m_start_kg"].iloc[0] == pytest.approx(250.0, abs=1e-12)
        np.testing.assert_allclose(g["m_start_kg"].to_numpy()[1:], g["m_end_kg"].to_numpy()[:-1], atol=1e-12)
        np.testing.assert_allclose(g["fuel_kg"], g["m_start_kg"] - g["m_end_kg"], atol=1e-12)
        assert g["order_fuel_kg"].iloc[0] == pytest.approx(250.0 - g["m_end_kg"].iloc[-1], abs=1e-9)
        assert g["order_fuel_kg"].iloc[0] == pytest.approx(g["fuel_kg"].sum(), abs=1e-9)
        assert g["order_catalog_fuel_kg"].iloc[0] == pytest.approx(sum(cost[(a, b)] for a, b in
                                                                       itertools.pairwise(sites)), abs=1e-9)
        for leg in g.itertuples():
            nodes = legs[(legs["order"] == order) & (legs["leg"] == leg.leg)]
            assert nodes["m"].iloc[0] == pytest.approx(leg.m_start_kg, abs=1e-9)
            assert nodes["m"].iloc[-1] == pytest.approx(leg.m_end_kg, abs=1e-9)
            assert nodes["t"].iloc[-1] == pytest.approx(3600 * leg.tf_h)
    assert md["search"]["n_orders"] == 2 and md["start"] == "P1"
    assert rc == (0 if tour[tour["order"] == md["best_order"]]["converged"].all() else 3)
    assert f"best order {md['best_order']}" in text
    assert (tmp_path / "tour" / "tour_best.png").stat().st_size > 10_000
    assert "Best order found" in (tmp_path / "tour" / "tour.md").read_text()


def _report_rows(order: str, rank: int, fuels: list[float], csum: float, ok: bool = True) -> list[dict]:
    m, out = 250.0, []
    for i, f in enumerate(fuels, 1):
        a, b = order.split("-")[i - 1 : i + 1]
        out.append({
            "order": order, "catalog_rank": rank, "leg": i, "origin": a, "target": b, "mission": "",
            "hop_source": "computed", "tf_h": 2.0, "m_start_kg": m, "m_end_kg": m - f, "fuel_kg": f,
            "min_clearance_km": 0.05 + 0.01 * i, "audit_ok": ok, "audit_reason": "", "converged": ok,
            "catalog_fuel_kg": f + 0.01, "order_catalog_fuel_kg": csum, "order_fuel_kg": sum(fuels),
            "order_tf_h": 2.0 * len(fuels),
        })
        m -= f
    return out


def test_report_summary_and_markdown():
    """Per-order sums and % of the 30 kg budget (hand-computed), unconverged orders last, the paper's
    order set beside its published values, and the best order named."""
    import pandas as pd

    from hoplib.report.tour_report import order_summary, tour_markdown

    tour = pd.DataFrame(_report_rows("P1-P2-P3", 1, [1.0, 1.2], 2.3)
                        + _report_rows("P1-P3-P2", 2, [0.9, 1.0], 2.0, ok=False)
                        + _report_rows("P1-P2-P4", 0, [1.5, 1.5], 3.1))
    s = order_summary(tour, 30.0)
    assert list(s["order"]) == ["P1-P2-P3", "P1-P2-P4", "P1-P3-P2"]  # the unconverged one last
    assert s.loc[0, "chained_kg"] == pytest.approx(2.2)
    assert s.loc[0, "chained_pct"] == pytest.approx(2.2 / 0.3)
    assert s.loc[0, "catalog_sum_pct"] == pytest.approx(2.3 / 0.3)
    assert s.loc[0, "min_clearance_m"] == pytest.approx(60.0)
    md = {"m_wet_kg": 250.0, "m_dry_kg": 220.0, "start": "P1", "sites": ["P1", "P2", "P3"], "seed": 0,
          "search": {"bound": "held_karp", "n_orders": 2, "expanded": 3, "pruned": 0, "wall_s": 1e-4}}
    text, _ = tour_markdown(tour, md, {"order": "P1-P2-P4", "fuel_kg": 6.06, "budget_pct": 20.2})
    assert "summed catalog 6.06 kg, 20.2 %" in text
    assert "chained 3.000 kg (10.0 % of the 30 kg budget)" in text
    assert "**Best order found: P1-P2-P3**" in text
