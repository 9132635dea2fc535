# Smoke campaign for CI: a complete config (same schema as config/config.yaml) small enough to run in a few
# minutes while exercising every rule.  Differences from the paper campaign, and why:
#   missions   M01 (P1->P2, 17.6 km, converges in ~2 iterations) and M03 (P1->P4, 9.8 km, short, ~7 iterations)
#   seeds      [0, 1]                       (two seeds: seed statistics and std columns are exercised)
#   tf_grid_h  [1.5, 2.0, 4.0]              (three flight times: the Pareto selection has a real choice)
#   tour       sites [P1, P2, P4], k 1     (4 hops computed on the fly, one 2-leg order re-flown)
#   gravity_grid.spacing_km 0.5             (the 0.1 km grid takes far too long to build for CI)
#   warmstart.n_trials 15, n_startup_trials 8   (BO budget reduced from 50 / 10 for time)
#   model_error.runs 20                     (closed-loop runs per trajectory on each truth model; paper config: 100)
# Node counts N stay at 300 (warmstart.n_nodes, scp.n_intervals), every other setting is the paper's.
# The published numbers (paper:) are not repeated here: the workflow borrows them from config/config.yaml.
# Units are in every key's name or in workflow/schemas/config.schema.yaml.

data:
  # Folders searched (":"-separated) come from this environment variable; else the file is downloaded.
  search_path_env: HOPLIB_DATA_DIR
  shape: eros001708.tab            # the paper's 856-vertex, 1708-plate model
  clearance_shape: eros022540.tab  # finest model: clearance constraints and sites (scp.formulation safe)
  audit_shape: eros022540.tab      # finest model: every clearance audit
  files:
    eros001708.tab:
      url: https://sbnarchive.psi.edu/pds3/near/NEAR_A_5_COLLECTED_MODELS_V1_0/data/msi/eros001708.tab
      sha256: 35ca1477407ac6d5a5d11194f4f18c2f4b2b8205167937560dc708a287f7abd5
    eros001708.lbl:
      url: https://sbnarchive.psi.edu/pds3/near/NEAR_A_5_COLLECTED_MODELS_V1_0/data/msi/eros001708.lbl
      sha256: 7f76afaebde859e2b766776a6946b0fbe98e3b54bd08c519381f9ed21edc0b38
    eros007790.tab:
      url: https://sbnarchive.psi.edu/pds3/near/NEAR_A_5_COLLECTED_MODELS_V1_0/data/msi/eros007790.tab
      sha256: 183df4df96ea6c66dee7a4b2368dc706d81c4942fbfb043198260f5406233ff0
    eros007790.lbl:
      url: https://sbnarchive.psi.edu/pds3/near/NEAR_A_5_COLLECTED_MODELS_V1_0/data/msi/eros007790.lbl
      sha256: 9966474bc47bb8037b731150775d3962a58975bf481e9665b7f0e5c7b535d168
    eros022540.tab:
      url: https://sbnarchive.psi.edu/pds3/near/NEAR_A_5_COLLECTED_MODELS_V1_0/data/msi/eros022540.tab
      sha256: a3f22841e64573e7a18b6ccb3f2bd9bf0116ee59020cbce33ec1b3db251d1102
    eros022540.lbl:
      url: https://sbnarchive.psi.edu/pds3/near/NEAR_A_5_COLLECTED_MODELS_V1_0/data/msi/eros022540.lbl
      sha256: 77a30138d60f35d85f699f66dcc43bab339a0542ccacce0cb264555f8182dbe3
    n15acoeff.tab:                  # NEAR15A 15x15 gravity field (radio science), with its label (GM, radius)
      url: https://sbnarchive.psi.edu/pds3/near/NEAR_A_5_COLLECTED_MODELS_V1_0/data/rss/n15acoeff.tab
      sha256: e08068e2ea5167bee685ae00a8596144964e1da71ab16c51f2328f642d0be90e
    n15acoeff.lbl:
      url: https://sbnarchive.psi.edu/pds3/near/NEAR_A_5_COLLECTED_MODELS_V1_0/data/rss/n15acoeff.lbl
      sha256: 55b98e41e460e77862ff69f5601b1a2f650ef37d94ed899f90918e8fff9d9353

body:                               # paper Table II
  omega_rad_s: 3.312e-4             # rotation rate about +z
  density_kg_m3: 2670.0
  mu_km3_s2: 4.463e-4               # used only for the flat-body ballistic baseline
  mean_radius_km: 8.43              # used only for the flat-body ballistic baseline

spacecraft:                         # paper Table I
  m_wet_kg: 250.0
  m_dry_kg: 220.0
  thrust_max_kN: 0.01               # 10 N; kN = kg km/s^2, the library's thrust unit
  isp_s: 220.0
  g0_m_s2: 9.80665

sites_km:                           # paper Table IV (snapped to the nearest mesh vertex)
  P1: [-0.116, -3.076, 0.942]
  P2: [-17.578, -1.471, -0.551]
  P3: [15.032, -3.657, 0.466]
  P4: [8.325, -2.547, 5.859]
  P5: [-2.354, 8.431, -0.550]

missions:                           # paper Table III ids
  M01: [P1, P2]
  M03: [P1, P4]

seeds: [0, 1]
tf_grid_h: [1.5, 2.0, 4.0]         # subset of the paper's grid (Sec. III-C)

gravity_grid:                       # precomputed g and dg/dr (paper Sec. II-A)
  spacing_km: 0.5                   # paper: 0.1 (reduced for CI time)
  half_extent_km: [24.0, 14.8, 12.8]  # coarse box |x|,|y|,|z| (2 km nodes here; rounded up to whole cells)
  outer_factor: 2                     # outer level: nodes every 2 x coarse spacing (4 km here)...
  outer_half_extent_km: [40.0, 40.0, 40.0]  # ...over this box; exact gravity beyond it

warmstart:                          # paper Sec. III-A
  control_box_km: 15.0              # P1 in [-15, 15]^3
  n_nodes: 300                      # N intervals of the Bezier reference (N+1 nodes)
  effort_stride: 5                  # S: every fifth node
  weights: [0.1, 100.0, 1000.0]     # w1, w2, w3
  phi_buf_km: 0.5
  n_trials: 15                      # GP-BO evaluations (paper: 50; reduced for CI time)
  n_startup_trials: 8               # random trials before the GP takes over (paper: 10)

scp:                                # paper Sec. III-B
  n_intervals: 300
  gravity_source: exact             # grid | exact: exact Werner-Scheeres costs ~18 ms per iteration (of ~170 ms) and avoids grid error; the Monte Carlo always uses the grid
  d_safe_km: 0.05
  glide_slope_deg: 60.0
  glide_radius_km: 0.8
  pointing_cos: 0.1
  trust_init_km: 20.0
  trust_min_km: 0.5
  trust_max_km: 15.0
  trust_shrink: 0.7
  trust_grow: 1.2
  w_virtual: 1.0e+4
  w_slack: 1.0e+5
  tol_position_km: 1.0e-2
  tol_virtual: 1.0e-3
  tol_slack_km: 1.0e-3
  max_iterations: 25
  # Beyond the paper (issue: collision-free on the real Eros).  formulation: safe | paper -- paper reproduces
  # the published method (nearest-facet half-spaces of data.shape at the nodes, ||dR||_F/N < tol, no audit gate)
  formulation: safe
  interior_points: 2                # FOH clearance points inside every interval (safe)
  adaptive_point: true              # one more clearance point per interval where the reference is nearest the surface
  gravity_points: 5                 # gravity samples per interval of the dynamics model (safe): 5 = quartic in time
  contraction_start: 6              # from iteration 6, a node move that does not shrink caps the trust radius (safe)
  contraction_ratio: 0.9            # ... "shrink": below 0.9 x the previous iteration's largest node move
  contraction_factor: 0.5           # ... and the cap then halves every iteration
  contraction_release: step         # a capped subproblem that is infeasible releases the cap one step (step) or whole (full)
  contraction_progress_kg: null     # e.g. 1.0e-3: an iterate 1 g below the solve's lowest fuel releases the cap (null: off)
  polish_passes: 0                  # safe: re-linearized passes after convergence (the paper formulation always makes its one)
  audit_margin_km: 0.001            # converged only if cruise clearance >= d_safe - 1 m on data.audit_shape
  audit_glide_tol_km: 0.001         # ... and every glide-region node lies within 1 m of its glide cone
  replay_tol_km: 0.02               # ... and the open-loop replay on exact gravity ends within 20 m
  replay_vtol_kms: 2.0e-5           # ... and 20 mm/s of the target
  audit_samples: 8                  # dense audit points per interval
  replay_substeps: 2                # RK4 steps per interval of the audit replay
  site_normal_radius_km: 0.25       # site normals on the clearance shape: facets within this radius
  conic_solver: hopipm              # hopipm | clarabel | qoco: solver of the SCP subproblems (clarabel: the reference and the fallback; hoplib bench solvers compares them)
  trust_rule: contraction           # contraction | scvx: merit-function ratio test (safe formulation; README "the trust rule")
  scvx_rho: [0.0, 0.25, 0.7]        # scvx: reject below rho0, shrink below rho1, grow above rho2
  scvx_shrink: 0.5
  scvx_grow: 2.0
  scvx_trust_min_km: 0.001
  scvx_merit_weights: [0.01, 0.1]   # scvx merit: fuel (ln m) + w_d x dynamics defect + w_c x clearance violation
  keep_active_points: false         # an adaptive clearance point once near binding stays in the set (safe)
  scvx_stop_rel: 0.0               # scvx: also converged when the predicted merit decrease <= this x |merit| (0: off)
  tol_fuel_kg: null                 # e.g. 1.0e-4: contraction rule also converged when the fuel moves <= this (null: off)
  tol_fuel_move_km: 0.03            # ... with a largest node move of at most this (km)
  glide_membership: position        # nodes carrying the glide cones (safe): position | entered | frozen | reach | band
  glide_reach_km: 0.8               # reach: at most this trust radius (km) is added to glide_radius_km
  glide_band_km: 0.05               # band: a node enters within glide_radius_km, stays within glide_radius_km + this (km)
  glide_band_start: 1               # band: from this SCP iteration on (earlier ones by position)

selection:
  method: utopia                    # d_k = sqrt(t^2 + w_m (1 - m)^2), w_m = m_wet / (m_wet - m_dry)

ablation:
  seed: 0

perturbation:                       # paper Sec. IV-D
  n_targets: 10
  offset_km: 0.015
  trust_km: 1.0
  first_reference: shifted          # first reference of a re-solve: the nominal hop moved by the ballistic variation that
                                    # reaches the displaced target (shifted), or the nominal hop itself (nominal: the paper's protocol)

montecarlo:                         # paper Sec. IV-D
  runs: 500
  kp_s2: 1.0e-3
  kv_s: 5.0e-2
  sigma_r0_km: 0.010
  sigma_actuation: 0.02
  substeps: 5
  exact_gravity_runs: 20            # per trajectory of seed 0, flown on the exact polyhedral gravity
  audit_threshold_km: 0.15
  # Model error (issue 15): truth models the selected trajectories are flown on (one job each; the design model
  # 'nominal' is always flown too).  Each: name, and any of shape (another plate model, flown as the design field
  # plus the exact polyhedron difference), density_scale (factor, or near15a: GM matched to NEAR15A's),
  # com_offset_km ([x, y, z] km, or near15a: the centre of mass where NEAR15A's degree-1 terms put it, i.e. the
  # origin, instead of the uniform polyhedron's centroid, ~50 m away; see results/tables/gravity_vs_near15a.md).
  truth_models:
    - {name: shape22540, shape: eros022540.tab}
    - {name: density_plus5, density_scale: 1.05}
    - {name: density_minus5, density_scale: 0.95}
    - {name: density_sigma, density_scale: 1.011236}   # +1 sigma: 2.67 +/- 0.03 g/cm^3 (Yeomans et al. 2000, Science 289, 2085)
    - {name: density_near15a, density_scale: near15a}
    - {name: com_offset, com_offset_km: near15a}

model_error:                        # flights on the truth models (montecarlo.truth_models) (smoke: 20 runs)
  runs: 20                          # closed-loop runs per trajectory: the nominal Monte Carlo's first draws (paired)
  seeds: [0]                        # selected trajectories of these seeds, every mission
  open_loop_substeps: 2             # RK4 steps per node interval of the open-loop replays
  tube_points_per_interval: 2       # reference samples per SCP interval carrying the exact shape difference (closed loop)
  exact_check_runs: 1               # runs of the first trajectory re-flown on the exact shape difference (tube check)
  clearance_shape: eros022540.tab   # clearance of every run on this shape (exact signed distance)
  gravity_table:                    # results/tables/gravity_vs_near15a.md
    shapes: [eros001708.tab, eros022540.tab]
    max_degree: 6
    radius_factors: [1.05, 1.5, 2.0]  # x the Brillouin radius (outside it only)
    points: 2000                      # sphere points per radius

tour:                               # tour planner: only M01 (P1->P2) and M03 (P1->P4) are in this catalog, so
  start: P1                         # P2->P1, P2->P4, P4->P1, P4->P2 are computed on the fly (BO + 3-point sweep)
  sites: [P1, P2, P4]
  k: 1                              # one order re-flown (2 legs); the paper's 5-site order is not in this set
  reference_orders: []
  time_budget_h: null
  seed: 0
  init: bo
  tf_grid_h: null                   # the smoke grid: 3 flight times
  warm_start: per_tf                # leg t_f k starts from the hop's wet-mass solution at t_f k (or: selected)
  bound: held_karp

portfolio:                          # multi-start portfolio (beyond the paper)
  enabled: true
  candidates: [line, gp_minima, reverse, sobol]   # paper config: also bo_at_selected (a BO run per (mission, seed); CI time); reverse: no smoke mission has one
  gp_minima: 1
  sobol_points: 64
  sobol_minima: 1
  min_separation_km: 3.0
  corridor_km: 1.5
  seeds: null
  screen_intervals: null            # e.g. 100: screen every candidate at this N, finish each new corridor's best at scp.n_intervals (null: off)
  screen_finish: start              # screen: finish from the candidate's warm start (start) | its coarse solution interpolated (coarse)

corridor_sweep:                     # beyond the paper (hoplib.multistart): each portfolio corridor over the t_f grid
  enabled: true
  selection: utopia                 # best-of-portfolio: utopia (the paper's utopia point of the multi-start front) | selected_tf (cheapest at the seeds' selected t_f)
  paper_starts: true                # also solve at every grid t_f from the paper formulation's hop (ablation seed) at that t_f
  repair_rounds: 3                  # then mend the front: each front hop solved at its neighbouring grid times (0: off)

# Partial reruns (see README / workflow docs): restrict the per-(mission, seed) targets, e.g.
#   snakemake --config missions_only='[M02]' --forcerun optimize
# Left unset (null) here: the default target is the whole campaign.
missions_only: null
seeds_only: null

