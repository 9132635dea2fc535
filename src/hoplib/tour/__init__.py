"""Tour planner: the cheapest order to visit a set of surface sites, each leg flown at the mass the
previous one left (the paper's "optimal multi-site tour sequencing", Sec. IV-A / V).

Two stages:

1. **Order search on catalog costs.**  ``cost[i, j]`` is the fuel (kg) of the selected hop i -> j at the
   wet mass (the catalog, or a hop computed on the fly for a pair the catalog lacks).  Every visiting
   order starts at the start site and visits each other site once (an open path, no return): there are
   (n-1)! of them.  :func:`hoplib.tour.search.k_best_orders` finds the K cheapest exactly by depth-first
   branch and bound with an admissible lower bound on the cost still to come:

   * ``bound="held_karp"`` (default): the exact cheapest completion from (current site, unvisited set),
     a Held-Karp table (:func:`hoplib.tour.search.completion_table`, O(n^2 2^n) time, O(n 2^n) memory)
     computed once; the search then only walks paths that can still be among the K best.
   * ``bound="min_in"``: the sum, over unvisited sites, of the cheapest edge that could enter each of them
     (from the current site or another unvisited site): no table, weaker pruning.
   * ``bound="none"``: the partial cost alone (costs are non-negative, so 0 bounds the rest).

   :func:`hoplib.tour.search.brute_force_orders` enumerates all (n-1)! orders (the reference).

   ``python -m hoplib.bench.tour`` measures the three at 5, 8 and 10 sites on synthetic cost matrices.

2. **Chained re-optimization.**  Each of the best K orders (and any reference order, e.g. the paper's
   P1-P2-P3-P4-P5) is flown leg by leg: leg i starts at the final mass of leg i-1 (leg 1 at m_wet).  Each
   leg is a t_f sweep with a spacecraft whose ``m_wet_kg`` is the leg's start mass and the utopia
   selection at that mass.  Warm start (``warm_start``): ``"per_tf"`` (default) solves each t_f from the
   hop's own wet-mass solution at that t_f (the catalog's sweep point; positions, velocities, mass profile
   scaled to the start mass), so every point stays in the basin the catalog found; ``"selected"`` runs
   :func:`hoplib.mission.solve.compute_sweep` from the positions of the hop's selected solution.  With
   ``"selected"`` the short-t_f points start from a long-t_f path and can land in a worse basin, which
   widens the fuel span the utopia rule normalises over and moves the selection (smoke run, P2->P4 from
   248.56 kg: 2.89 kg at 1.5 h instead of 2.19 kg, and the utopia pick moved from 4.0 h to 2.0 h, +0.26 kg).
   Only the start mass changes: the tank's dry mass stays ``m_dry_kg`` (220 kg),
   so the SCP's terminal bound z_N >= ln(m_dry / m_start) still stops at the same empty tank, the thrust
   bound T_max / m uses the true mass, and the utopia weight w_m = m_start / (m_start - m_dry) grows as
   the tank empties (the leg's own selection rule "at that mass").  With a total-time budget (instead of
   the utopia rule) the per-leg
   t_f are chosen among each leg's converged sweep points to minimise the summed fuel subject to
   sum t_f <= budget (:func:`hoplib.tour.search.budget_choice`, exact Pareto dynamic programme over legs);
   legs whose choice
   or start mass changed are then re-solved at their chosen t_f and true start mass, so the chain stays
   exact.

Chained-mass consistency (:func:`hoplib.tour.chain.check_chain`): every leg starts at the previous leg's
final mass, and the tour's fuel equals m_wet - m_final.

Modules: ``search`` (pure order search), ``chain`` (mass chaining, ranking), ``legs`` (the hops on the
SCP), ``tables`` (tables, metadata, settings); the file step is :func:`hoplib.steps.tour.run_tour`.

Units: km, s, kg; flight times in h where the name says so.
"""
