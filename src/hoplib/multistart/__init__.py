"""Multi-start portfolio (beyond the paper; the paper's protocol, one BO warm start per seed and the sweep
from 1.5 h, stays the catalog of Table III).

Per (mission, seed), at the flight time t* the seed's own sweep selected (utopia point), SCP is started
from the candidates of ``portfolio.candidates`` (:mod:`.starts`); the found ones are grouped into corridors
across seeds and candidates, each corridor is flown over the whole t_f grid (:mod:`.corridors`), and the
mission's multi-start front and its best-of-portfolio hop are taken over every row (:mod:`.front`).

One way: ``rows`` (row schema, audit floors) <- ``starts`` <- ``corridors`` <- ``front``; ``settings``
holds the two config sections.  The pipeline's file steps are :mod:`hoplib.steps.multistart`.
"""
