"""Model error: fly the selected trajectories on gravity they were not designed on, and compare the
constant-density polyhedron with the measured NEAR15A field.

Truth models (config ``montecarlo.truth_models``, one job each).  The design field g_d is the one the
nominal Monte Carlo uses (the gravity grid of the constant-density design polyhedron).  A truth model with
density scale s, centre-of-mass offset d and, optionally, another shape S_t has

    g_t(r) = s [ g_d(r - d) + dg(r - d) ] - w^2 (d_x, d_y, 0),      dg = g_exact(S_t) - g_exact(S_design)

(both polyhedra at the design density).  The last term is the centrifugal change: a body rotates about its
centre of mass, so moving the mass by d moves the rotation axis with it (w = omega z^, rad/s).  A constant
density polyhedron's field is linear in density, so s scales it exactly.

``density_scale: near15a`` matches the polyhedron's GM to NEAR15A's; ``com_offset_km: near15a`` moves the
centre of mass to where NEAR15A's degree-1 terms put it (they are zero: the origin), from the uniform
polyhedron's centroid.

Closed loop, the shape difference dg is represented along each reference trajectory (the tracked runs stay
within metres to tens of metres of it): dg and its gradient dJ are evaluated exactly at samples p_k of the
reference, and a point r is mapped to its nearest reference segment, dg(r) ~ dg(p) + dJ(p) (r - p) with p the
projection and dg, dJ linear along the segment.  ``exact_check_runs`` runs of the first trajectory are
re-flown on the exact difference to bound this approximation.  Open loop (the node control history replayed
without feedback, :func:`hoplib.dynamics.propagation.propagate`) leaves that tube; it flies exact gravity, as
the audit replay does: s g_exact(S_t)(r - d) - w^2 (d_x, d_y, 0), against the replay on the exact design
polyhedron (so the drift measures the model error, not the design grid's).

Per run: miss and terminal velocity error against the reference's last node, minimum clearance over
the cruise steps on the clearance shape (exact signed distance below the audit threshold).  Per trajectory:
the open-loop terminal miss, its drift from the design polyhedron's open-loop replay, and its minimum
cruise-node clearance.  Draws are those of the nominal Monte Carlo (same run index -> same dispersion and
noise), so runs pair across truth models.

Modules: ``config`` (truth models, settings, data files), ``truth`` (truth fields and their kernels),
``flight`` (closed-loop runs and open-loop replay per model), ``summary`` (the tables), ``near`` (the
gravity comparison with NEAR15A).

Units: km, s, kg internally; the tables report m, mm/s.
"""
