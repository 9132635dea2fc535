"""hoplib.bench.scaling: the growth-exponent fit and the tables on synthetic times (t = c n^k), the
campaign estimator's arithmetic (stratified mean, job time, ratio), and the site extension (distinct mesh
vertices after the paper's sites, each the farthest vertex from those before it)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hoplib.bench.scaling import (
    Stratum,
    campaign_job_time,
    campaign_table,
    extend_sites,
    growth_exponent,
    interleave,
    mean_se,
    ordered_missions,
    scaling_table,
    stratified_mean,
)
from hoplib.models.body import snap_site


@pytest.mark.parametrize("k", [0.5, 1.0, 2.0, 3.0])
def test_growth_exponent_of_a_power_law(k):
    n = np.array([100, 200, 300, 600])
    assert growth_exponent(n, 0.37 * n**k) == pytest.approx(k, abs=1e-12)


def test_growth_exponent_ignores_missing_and_needs_two_sizes():
    assert growth_exponent([100, 200, 300], [1.0, math.nan, 9.0]) == pytest.approx(2.0)
    assert math.isnan(growth_exponent([300, 300], [1.0, 2.0]))


def test_scaling_table_ratios_and_exponent():
    n = [100, 200, 300, 600]
    series = {"quadratic": [2e-6 * x**2 for x in n], "linear": [1e-3 * x for x in n]}
    text = scaling_table("N", n, series, 300, {"linear": ["a", "b", "c", "d"]})
    rows = {line.split("|")[1].strip(): line for line in text.splitlines()[2:]}
    quad = [c.strip() for c in rows["quadratic"].split("|")[2:-1]]
    assert quad[2].startswith("x1.00 (0.18 s")  # the baseline N = 300: 2e-6 * 9e4 s
    assert quad[3].startswith("x4.00") and quad[0].startswith("x0.11")  # (600/300)^2, (100/300)^2
    assert quad[4] == "2.00"
    lin = [c.strip() for c in rows["linear"].split("|")[2:-1]]
    assert lin[3] == "x2.00 (0.6 s, d)" and lin[4] == "1.00"
    assert "N = 300 (baseline)" in text.splitlines()[0]
    with pytest.raises(ValueError):
        scaling_table("N", n, {"x": [1.0, 2.0, 3.0, 4.0]}, 150)


def test_ordered_missions_count():
    m = ordered_missions(["A", "B", "C", "D", "E"])
    assert len(m) == 20 and m["A-B"] == ["A", "B"] and m["B-A"] == ["B", "A"]
    assert all(a != b for a, b in m.values())


def test_interleave_spreads_each_group_over_the_order():
    old, new = [f"M{i:02d}" for i in range(1, 21)], [f"N{i}" for i in range(10)]
    order = interleave([old, new])
    assert sorted(order) == sorted(old + new)
    assert [m for m in order if m in old] == old and [m for m in order if m in new] == new  # own order kept
    for k in range(1, len(order) + 1):  # every prefix holds each group in proportion, within one item
        assert abs(sum(m in new for m in order[:k]) - k * 10 / 30) <= 1.0


def test_mean_se_finite_population():
    assert mean_se([1.0, 2.0, 3.0], 3) == (2.0, 0.0)  # every value measured: no sampling error
    m, se = mean_se([1.0, 2.0, 3.0], 5)
    assert m == 2.0 and se == pytest.approx(1.0 / math.sqrt(3) * math.sqrt(2 / 4))
    assert math.isnan(mean_se([4.0])[1])


def test_stratified_mean_weights_each_group_by_its_size():
    strata = [Stratum(20, (1.0,) * 20), Stratum(70, (3.0, 3.0))]
    assert stratified_mean(strata)[0] == pytest.approx((20 * 1.0 + 70 * 3.0) / 90)
    assert stratified_mean(strata)[1] == 0.0  # zero spread in the sample, the first group complete


def test_campaign_ratio_with_equal_per_mission_times_is_the_mission_ratio():
    """Same per-solve time in every group: the 10/5-site job-time ratio is 90/20, exponent log2(4.5)."""
    old, new = Stratum(20, (5.0,) * 20), Stratum(70, (5.0, 5.0, 5.0))
    e5 = campaign_job_time([old], 10, 9, 4.0, (12.0, 0.5))
    e10 = campaign_job_time([old, new], 10, 9, 4.0, (12.0, 0.5))
    # one job per mission: its 4 s overhead once, then 10 seeds x (9 solves + warm start)
    assert e5["job_s"] == pytest.approx(20 * (4.0 + 10 * (9 * 5.0 + 12.0)))
    assert e10["job_s"] / e5["job_s"] == pytest.approx(4.5)
    assert e5["job_se_s"] == pytest.approx(20 * 10 * 0.5)
    text = campaign_table([5, 10], [e5, e10], ["20 of 20", "20 of 20 + 3 of 70"], 10, 9, 4.0)
    job = next(line for line in text.splitlines() if line.startswith("| campaign job time"))
    assert job.split("|")[-3].strip() == "x4.50"
    assert float(job.split("|")[-2]) == pytest.approx(math.log(4.5) / math.log(2), abs=5e-3)
    assert "10 sites x4.50 +- " in text


def test_extend_sites_distinct_vertices_after_the_paper_sites(core_shape, config):
    paper = config["sites_km"]
    sites = extend_sites(core_shape, paper, 10)
    assert list(sites)[:5] == list(paper) and len(sites) == 10
    assert all(sites[k] == [float(c) for c in v] for k, v in paper.items())
    snapped = [snap_site(core_shape, k, v) for k, v in sites.items()]
    assert len({s.vertex for s in snapped}) == 10  # ten distinct vertices
    assert all(s.snap_km == 0.0 for s in snapped[5:])  # the new sites are mesh vertices
    V = core_shape.vertices
    for j in range(5, 10):  # each new site: the vertex farthest from every site before it
        before = V[[s.vertex for s in snapped[:j]]]
        d = np.min(np.linalg.norm(V[:, None, :] - before[None], axis=2), axis=1)
        assert d[snapped[j].vertex] == pytest.approx(d.max())
    assert extend_sites(core_shape, paper, 10) == sites  # deterministic
    with pytest.raises(ValueError):
        extend_sites(core_shape, paper, 4)
