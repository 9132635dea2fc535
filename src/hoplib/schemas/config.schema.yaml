$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  hoplib campaign configuration. Units: km, s, kg unless a key's name says otherwise
  (thrust in kN = kg km/s^2). Defaults are the paper's values; this schema is their only home (the library's
  settings classes carry none). Every settings key has a default or is required; the paper's published numbers are reference data
  (config/paper.yaml, src/hoplib/schemas/paper.schema.yaml).
type: object
additionalProperties: false
definitions:
  vec3:
    type: array
    items: {type: number}
    minItems: 3
    maxItems: 3
properties:
  data:
    type: object
    additionalProperties: false
    description: Where the NEAR PDS files come from.
    properties:
      search_path_env: {type: string, default: HOPLIB_DATA_DIR, description: "environment variable holding ':'-separated data folders"}
      shape: {type: string, default: eros001708.tab, description: "plate model of the gravity field (and, with scp.formulation paper, of the clearance constraints and the sites)"}
      clearance_shape: {type: string, default: eros022540.tab, description: "plate model the clearance constraints and the sites are built on (scp.formulation safe): the finest model of the data set"}
      audit_shape: {type: string, default: eros022540.tab, description: "plate model every clearance audit measures on (the finest model; never the mesh of the constraints' linearization)"}
      files:
        type: object
        description: "file name -> {url, sha256}"
        additionalProperties:
          type: object
          additionalProperties: false
          required: [url, sha256]
          properties:
            url: {type: string}
            sha256: {type: string, pattern: "^[0-9a-f]{64}$"}
    required: [files]
  body:
    type: object
    default: {}
    additionalProperties: false
    description: 433 Eros physical properties (paper Table II).
    properties:
      omega_rad_s: {type: number, exclusiveMinimum: 0, default: 3.312e-4, description: rotation rate about +z, rad/s}
      density_kg_m3: {type: number, exclusiveMinimum: 0, default: 2670.0, description: bulk density, kg/m^3}
      mu_km3_s2: {type: number, exclusiveMinimum: 0, default: 4.463e-4, description: "gravitational parameter, km^3/s^2 (ballistic baseline only)"}
      mean_radius_km: {type: number, exclusiveMinimum: 0, default: 8.43, description: "mean radius, km (ballistic baseline only)"}
  mesh:
    type: object
    default: {}
    additionalProperties: false
    description: Checks of a body read from a mesh file (hoplib.api.Body.from_file, hoplib hop --body) and of the sites asked for on it.
    properties:
      metre_radius_km: {type: number, exclusiveMinimum: 0, default: 1000.0, description: "a mesh read without scale whose mean radius exceeds this many km is refused as a mesh in metres (no small body is that large), km"}
      site_tolerance_edges: {type: number, exclusiveMinimum: 0, default: 1.0, description: "a requested site farther off the surface than this many mean edge lengths of the mesh is refused (dimensionless)"}
      cli_surface_tol_km: {type: number, minimum: 0, default: 0.5, description: "default of hoplib hop / sweep --surface-tol on the config's body: a FROM / TO farther than this from the surface is refused before it is snapped to a vertex, km (the 1708-plate model's plate edges: 1.25 km mean)"}
      volume_rel_tol: {type: number, exclusiveMinimum: 0, default: 0.05, description: "a clearance or audit mesh (hoplib.api.Body.with_shapes) whose volume differs from the gravity mesh's by more than this fraction is refused as another body (dimensionless)"}
  spacecraft:
    type: object
    default: {}
    additionalProperties: false
    description: Spacecraft (paper Table I).
    properties:
      m_wet_kg: {type: number, exclusiveMinimum: 0, default: 250.0}
      m_dry_kg: {type: number, exclusiveMinimum: 0, default: 220.0}
      thrust_max_kN: {type: number, exclusiveMinimum: 0, maximum: 1.0, default: 0.01, description: "maximum thrust in kN (= kg km/s^2); 10 N = 0.01"}
      isp_s: {type: number, exclusiveMinimum: 0, default: 220.0, description: specific impulse, s}
      g0_m_s2: {type: number, exclusiveMinimum: 0, default: 9.80665, description: standard gravity, m/s^2}
  sites_km:
    type: object
    description: "site name -> [x, y, z] body-fixed, km (snapped to the nearest mesh vertex)"
    additionalProperties: {$ref: "#/definitions/vec3"}
    minProperties: 2
  missions:
    type: object
    description: "mission id -> [origin site, target site], in table order"
    propertyNames: {pattern: "^M[0-9]{2}$"}
    additionalProperties:
      type: array
      items: {type: string}
      minItems: 2
      maxItems: 2
    minProperties: 1
  seeds:
    type: array
    items: {type: integer, minimum: 0}
    minItems: 1
    uniqueItems: true
    default: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
  tf_grid_h:
    type: array
    description: flight-time grid, hours, ascending
    items: {type: number, exclusiveMinimum: 0, maximum: 24}
    minItems: 1
    uniqueItems: true
    default: [1.5, 1.75, 2.0, 2.25, 2.5, 3.0, 3.5, 4.0, 4.5]
  gravity_grid:
    type: object
    default: {}
    additionalProperties: false
    description: Precomputed gravity interpolant (paper Sec. II-A).
    properties:
      spacing_km: {type: number, exclusiveMinimum: 0, default: 0.1, description: node spacing, km}
      half_extent_km: {$ref: "#/definitions/vec3", default: [24.0, 14.8, 12.8], description: "half-widths of the coarse grid box, km (the body must lie more than one outer spacing inside it)"}
      outer_factor: {type: integer, minimum: 1, default: 2, description: "outer-level spacing / coarse spacing (coarse spacing = 4 x spacing_km)"}
      outer_half_extent_km:
        description: "half-widths of the outer grid box, km (>= half_extent_km); null: no outer level. Beyond it: exact gravity"
        default: [40.0, 40.0, 40.0]
        oneOf:
          - {$ref: "#/definitions/vec3"}
          - {type: "null"}
  warmstart:
    type: object
    default: {}
    additionalProperties: false
    description: Physics-informed BO warm start (paper Sec. III-A).
    properties:
      control_box_km: {type: number, exclusiveMinimum: 0, default: 15.0, description: "P1 in [-b, b]^3, km"}
      n_nodes: {type: integer, minimum: 10, default: 300, description: "intervals N of the reference (N+1 nodes)"}
      effort_stride: {type: integer, minimum: 1, default: 5}
      weights: {type: array, items: {type: number, minimum: 0}, minItems: 3, maxItems: 3, default: [0.1, 100.0, 1000.0]}
      phi_buf_km: {type: number, minimum: 0, default: 0.5}
      n_trials: {type: integer, minimum: 1, default: 50}
      n_startup_trials: {type: integer, minimum: 1, default: 10}
      accel_unit: {type: string, enum: ["km/s^2", "m/s^2", "mm/s^2"], default: "m/s^2", description: "unit of u_req inside J_BO"}
      objective_transform: {type: string, enum: [log, none], default: log, description: "GP models ln J_BO (log) or J_BO (none)"}
      clear_tol_km: {type: number, minimum: 0, default: 1.0e-9, description: "tolerance of the 'clears the body' test, km"}
  scp:
    type: object
    default: {}
    additionalProperties: false
    description: Sequential convex programming (paper Sec. III-B).
    properties:
      n_intervals: {type: integer, minimum: 10, default: 300}
      gravity_source: {type: string, enum: [grid, exact], default: exact, description: "gravity in the SCP linearization: precomputed grid (as the paper) or exact polyhedron"}
      d_safe_km: {type: number, minimum: 0, default: 0.05}
      glide_slope_deg: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 90, default: 60.0}
      glide_radius_km: {type: number, minimum: 0, default: 0.8}
      pointing_cos: {type: number, minimum: -1, maximum: 1, default: 0.1}
      trust_init_km: {type: number, exclusiveMinimum: 0, default: 20.0}
      trust_min_km: {type: number, exclusiveMinimum: 0, default: 0.5}
      trust_max_km: {type: number, exclusiveMinimum: 0, default: 15.0}
      trust_shrink: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.7}
      trust_grow: {type: number, minimum: 1, default: 1.2}
      w_virtual: {type: number, minimum: 0, default: 1.0e+4}
      w_slack: {type: number, minimum: 0, default: 1.0e+5}
      tol_position_km: {type: number, exclusiveMinimum: 0, default: 1.0e-2}
      tol_virtual: {type: number, exclusiveMinimum: 0, default: 1.0e-3}
      tol_slack_km: {type: number, exclusiveMinimum: 0, default: 1.0e-3}
      max_iterations: {type: integer, minimum: 1, default: 25}
      formulation: {type: string, enum: [safe, paper], default: safe, description: "safe: clearance from data.clearance_shape by the clearance gradient at the nodes and interior FOH points, largest-node-move position test, converged only when the audit passes; paper: the published method (nearest-facet half-spaces of data.shape at the nodes, ||dR||_F/N test, no audit gate)"}
      interior_points: {type: integer, minimum: 0, maximum: 8, default: 2, description: "clearance points inside every interval (safe formulation), at fractions j/(m+1)"}
      adaptive_point: {type: boolean, default: true, description: "safe formulation: one more clearance point per interval, at the fraction where the reference's path is nearest the clearance shape (the minimizer of the in-interval clearance, re-found every iteration)"}
      gravity_points: {type: integer, enum: [3, 5], default: 5, description: "gravity samples per interval of the SCP's dynamics model (safe formulation): 3 = nodes and midpoint (the quadratic in time of the paper formulation), 5 = also the quarter points (quartic in time)"}
      contraction_start: {type: integer, minimum: 0, default: 6, description: "safe formulation: from this iteration on, the first iterate whose largest node move is not below contraction_ratio times the previous one caps the trust radius at contraction_factor times that move, and every later iteration multiplies min(cap, move) by contraction_factor, so an oscillating iteration contracts to a fixed point; 0 = off (the paper formulation is always off)"}
      contraction_factor: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.5, description: "per-iteration factor of the contraction cap on the trust radius"}
      contraction_release: {type: string, enum: [step, full], default: step, description: "safe formulation, contraction rule: a subproblem that the engaged cap made infeasible (a node that entered a glide region outside its cone, which a capped step cannot bring inside) releases the cap one step (step: divided by contraction_factor, so k failed subproblems in a row before a step large enough) or whole (full: the next subproblem has the defect-driven radius, and the cap engages again from its move); the reference stays"}
      contraction_progress_kg: {type: [number, "null"], minimum: 0, default: null, description: "safe formulation, contraction rule: an iterate whose fuel is below the lowest of the solve's earlier iterates by more than this, kg (virtual control and slack within their tolerances), neither engages the contraction cap nor keeps it engaged: a long descent whose node moves do not shrink while the fuel falls is not an oscillation.  null or 0: off (the cap follows the node moves only)"}
      contraction_ratio: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.9, description: "a node move counts as contracting when it is below this fraction of the previous iteration's"}
      polish_passes: {type: integer, minimum: 0, default: 0, description: "safe formulation: re-linearized passes after convergence, each kept only if it passes the tests and the audit (0: the converged, audited iterate is the answer; a pass moved the fuel by at most 0.05 g on the smoke missions' nine-point sweeps and cost 15-22 % of the sweeps' time).  The paper formulation always makes its one unconditional pass"}
      audit_margin_km: {type: number, minimum: 0, default: 0.001, description: "audit tolerance, km: cruise clearance >= d_safe - margin, glide path no deeper than margin"}
      audit_glide_tol_km: {type: number, minimum: 0, default: 0.001, description: "audit tolerance, km: every node within glide_radius_km of a site lies inside that site's glide cone, cos(alpha) |r - r_s| - n_s . (r - r_s) <= this (the safe formulation's convergence needs it; the node-move test alone can accept a node that entered a glide region outside its cone)"}
      replay_tol_km: {type: number, exclusiveMinimum: 0, default: 0.02, description: "open-loop replay terminal position tolerance, km (safe formulation gate)"}
      replay_vtol_kms: {type: number, exclusiveMinimum: 0, default: 2.0e-5, description: "open-loop replay terminal velocity tolerance, km/s (20 mm/s)"}
      audit_samples: {type: integer, minimum: 1, default: 8, description: "dense audit points per node interval (cubic Hermite of the nominal and of every replay step)"}
      replay_substeps: {type: integer, minimum: 1, default: 2, description: "RK4 steps per node interval of the open-loop audit replay (exact gravity)"}
      site_normal_radius_km: {type: number, exclusiveMinimum: 0, default: 0.25, description: "sites on the clearance shape: normal = area-weighted facet normals within this radius of the projected site, km"}
      conic_solver: {type: string, enum: [clarabel, qoco, hopipm], default: hopipm, description: "solver of every SCP subproblem (the same conic problem): clarabel (the reference); qoco (QOCO 0.1, tolerances set to Clarabel's 1e-8; no infeasibility certificate, and on the N = 300 subproblems it ends in numerical_error where Clarabel solves them); or hopipm (hoplib.scp.ipm, an interior-point method ordered by the hop's stages, Clarabel's tolerances; a subproblem it does not end optimal is solved again by Clarabel and counted as solver_fallback). See hoplib bench solvers"}
      trust_rule: {type: string, enum: [contraction, scvx], default: contraction, description: "trust-region rule of the safe formulation: contraction (radius follows the dynamics defect, capped once the largest node move stalls, see contraction_start) or scvx (ratio test on the exact-penalty merit: fuel + w_virtual x true dynamics defect (1-norm per interval) + w_slack x exact clearance violation; a step is accepted, and the radius shrunk, kept or grown, by the ratio of actual to predicted merit decrease; a rejected step leaves the reference where it was).  The paper formulation keeps its own rule"}
      scvx_rho: {type: array, items: {type: number}, minItems: 3, maxItems: 3, default: [0.0, 0.25, 0.7], description: "scvx ratio thresholds rho0 <= rho1 <= rho2: reject below rho0; accept and shrink below rho1; keep below rho2; grow above"}
      scvx_shrink: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.5, description: "scvx: factor on the trust radius after a rejected or poorly predicted step"}
      scvx_grow: {type: number, minimum: 1, default: 2.0, description: "scvx: factor on the trust radius after a well predicted step (ratio above rho2)"}
      scvx_trust_min_km: {type: number, exclusiveMinimum: 0, default: 0.001, description: "scvx: smallest trust radius, km (below tol_position_km, so a sequence of rejections ends at a step that passes the node-move test)"}
      scvx_merit_weights: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 2, maxItems: 2, default: [0.01, 0.1], description: "scvx merit weights (scaled units): on the 1-norm of the true dynamics defect (position km, velocity km/T0 per interval) and on the exact clearance violation (km, summed over the clearance points); an exact penalty needs them above the constraints' multipliers (a velocity defect costs about 1/v_ex fuel in ln m, v_ex scaled ~350)"}
      keep_active_points: {type: boolean, default: false, description: "safe formulation with adaptive_point: an interval's adaptive clearance point that has been within tol_position_km of binding stays in the set at its fraction on every later iteration (the adaptive point is still re-found), so the constraint set does not chatter between intervals"}
      scvx_stop_rel: {type: number, minimum: 0, default: 0.0, description: "scvx stationarity test: an accepted step whose predicted merit decrease is at most this fraction of the reference's merit (and not negative: the reference meets the subproblem's glide cones), with virtual control and slack below their tolerances, passes the convergence tests as the node-move test would (the audit gate still judges it); 0: off, only the node-move test"}
      tol_fuel_kg: {type: [number, "null"], minimum: 0, default: null, description: "safe formulation, contraction rule: the fuel-stationarity test, kg.  An iterate whose fuel differs from the previous iterate's by at most this, with the same number of glide-set nodes, its largest node move at most tol_fuel_move_km and the virtual control and slack below their tolerances, passes the convergence tests as the node-move test would (the audit gate still judges it): the nodes of a fuel-optimal hop can still slide along a flat valley of the fuel (a bang-bang switch, a coast), or follow an engaged contraction cap down, long after the fuel has stopped moving.  null or 0: off, only the node-move test (the paper formulation never applies it)"}
      tol_fuel_move_km: {type: number, minimum: 0, default: 0.03, description: "tol_fuel_kg: the largest node move, km, of an iterate that the fuel-stationarity test may end a solve at; the linearization error of the dynamics grows with the square of the move, and the open-loop replay with it"}
      glide_membership: {type: string, enum: [position, entered, frozen, reach, band], default: position, description: "which nodes carry the glide cones (safe formulation, both trust rules). position: the nodes of each reference within glide_radius_km (the set changes with the reference); entered: those and every node that was in an accepted reference's set; frozen: the nodes of the first reference within the radius, by index; reach: the nodes a step can bring into a glide region, those within glide_radius_km + min(trust radius, glide_reach_km) of the site (the set shrinks with the trust radius); band: a hysteresis band, a node enters when its reference lies within glide_radius_km and one in the previous subproblem's set stays while it lies within glide_radius_km + glide_band_km.  A node within the radius that does not carry a cone keeps its clearance constraint; a node outside it that does has both"}
      glide_reach_km: {type: number, minimum: 0, default: 0.8, description: "glide_membership reach: the largest trust radius, km, added to glide_radius_km (a km-wide radius would put the cones on every node)"}
      glide_band_km: {type: number, minimum: 0, default: 0.05, description: "glide_membership band: the width, km, of the hysteresis band beyond glide_radius_km within which a node already in the glide set keeps its cone (a node enters only within glide_radius_km)"}
      glide_band_start: {type: integer, minimum: 1, default: 1, description: "glide_membership band: the first SCP iteration of a solve whose glide set holds the previous subproblem's nodes within the band; the earlier ones are by position (1: from the first, e.g. contraction_start: once the steps are small)"}
  selection:
    type: object
    default: {}
    additionalProperties: false
    properties:
      method: {type: string, enum: [utopia], default: utopia}
  ablation:
    type: object
    default: {}
    additionalProperties: false
    properties:
      seed: {type: integer, minimum: 0, default: 0}
  perturbation:
    type: object
    default: {}
    additionalProperties: false
    properties:
      n_targets: {type: integer, minimum: 1, default: 10}
      offset_km: {type: number, exclusiveMinimum: 0, default: 0.015}
      trust_km: {type: number, exclusiveMinimum: 0, default: 1.0}
      first_reference:
        enum: [nominal, shifted]
        default: shifted
        description: "first reference of a re-solve: the nominal hop (the paper's protocol) or the nominal hop moved by the ballistic variation (departure velocity change) that reaches the displaced target"
  montecarlo:
    type: object
    default: {}
    additionalProperties: false
    properties:
      runs: {type: integer, minimum: 1, default: 500}
      kp_s2: {type: number, minimum: 0, default: 1.0e-3, description: "position gain, 1/s^2"}
      kv_s: {type: number, minimum: 0, default: 5.0e-2, description: "velocity gain, 1/s"}
      sigma_r0_km: {type: number, minimum: 0, default: 0.010, description: "initial position dispersion (1 sigma per axis), km"}
      sigma_actuation: {type: number, minimum: 0, default: 0.02, description: "relative actuation noise (1 sigma)"}
      substeps: {type: integer, minimum: 1, default: 5, description: "RK4 steps per SCP interval"}
      exact_gravity_runs: {type: integer, minimum: 0, default: 10, description: "runs per trajectory of the exact-gravity seeds re-flown on the exact polyhedral gravity"}
      audit_threshold_km: {type: number, minimum: 0, default: 0.15}
      truth_models:
        description: >
          model error: truth models the selected trajectories are flown on (one job each; 'nominal', the design
          model, is reserved and always flown)
        type: array
        default: []
        items:
          type: object
          additionalProperties: false
          required: [name]
          properties:
            name: {type: string, pattern: "^[A-Za-z0-9_]+$", description: "job and table key"}
            shape: {type: ["string", "null"], default: null, description: "another plate model (a data.files entry); null = the design shape"}
            density_scale:
              description: "factor on body.density_kg_m3 (-), or near15a: the polyhedron's GM matched to NEAR15A's"
              default: 1.0
              anyOf:
                - {type: number, exclusiveMinimum: 0}
                - {type: string, enum: [near15a]}
            com_offset_km:
              description: "centre-of-mass offset [x, y, z] km, or near15a: to NEAR15A's centre of mass from the polyhedron's centroid"
              default: [0.0, 0.0, 0.0]
              anyOf:
                - {$ref: "#/definitions/vec3"}
                - {type: string, enum: [near15a]}
  model_error:
    type: object
    default: {}
    additionalProperties: false
    description: "model error study: flights on montecarlo.truth_models and the polyhedron vs NEAR15A table"
    properties:
      runs: {type: integer, minimum: 1, default: 100, description: "closed-loop runs per trajectory (the nominal Monte Carlo's first draws)"}
      seeds:
        type: array
        items: {type: integer, minimum: 0}
        minItems: 1
        default: [0]
        description: "selected trajectories of these seeds (every mission) are flown"
      open_loop_substeps: {type: integer, minimum: 1, default: 2, description: "RK4 steps per node interval of the open-loop replays"}
      tube_points_per_interval: {type: integer, minimum: 1, default: 2, description: "reference samples per SCP interval carrying the exact shape difference"}
      exact_check_runs: {type: integer, minimum: 0, default: 1, description: "runs of the first trajectory re-flown on the exact shape difference"}
      clearance_shape: {type: string, default: eros022540.tab, description: "plate model the clearance of every run is measured on"}
      gravity_table:
        type: object
        additionalProperties: false
        properties:
          shapes:
            type: array
            items: {type: string}
            minItems: 1
            default: [eros001708.tab, eros022540.tab]
            description: "constant-density plate models compared with NEAR15A"
          max_degree: {type: integer, minimum: 0, maximum: 15, default: 6}
          radius_factors:
            type: array
            items: {type: number, exclusiveMinimum: 1.0}
            minItems: 1
            default: [1.05, 1.5, 2.0]
            description: "sphere radii in units of the Brillouin radius (outside it only)"
          points: {type: integer, minimum: 1, default: 2000, description: "sphere points per radius"}
  tour:
    type: object
    additionalProperties: false
    default: {}
    description: >
      Tour planner (hoplib.tour): every visiting order of the sites ranked by summed catalog fuel, the best k
      (and the reference orders) re-flown leg by leg from the mass the previous leg left.
    properties:
      start: {type: string, default: P1, description: start site (a key of sites_km)}
      sites:
        description: "sites to visit (keys of sites_km, start included); null = every configured site"
        type: ["array", "null"]
        items: {type: string}
        minItems: 2
        uniqueItems: true
        default: null
      k: {type: integer, minimum: 1, default: 3, description: "orders re-optimized (the k cheapest on catalog fuel)"}
      reference_orders:
        description: "orders also re-optimized when they visit exactly the tour's sites from the start (the paper's Sec. IV-A tour)"
        type: array
        items: {type: array, items: {type: string}, minItems: 2}
        default: [[P1, P2, P3, P4, P5]]
      time_budget_h: {type: ["number", "null"], exclusiveMinimum: 0, default: null, description: "total flight-time budget, h (null: none; each leg takes its utopia t_f)"}
      seed: {type: integer, minimum: 0, default: 0, description: "catalog seed whose hops are the costs and warm starts; seed of hops computed on the fly"}
      init: {type: string, enum: [bo, line], default: bo, description: warm start of a hop the catalog lacks}
      tf_grid_h:
        description: "flight times of each leg's sweep, h, ascending; null = tf_grid_h"
        type: ["array", "null"]
        items: {type: number, exclusiveMinimum: 0}
        minItems: 1
        default: null
      warm_start: {type: string, enum: [per_tf, selected], default: per_tf, description: "each leg's sweep: per_tf = every t_f re-solved from the hop's own wet-mass solution at that t_f; selected = one ascending sweep (hoplib.mission.solve.compute_sweep) from the hop's selected trajectory"}
      bound: {type: string, enum: [held_karp, min_in, none], default: held_karp, description: "lower bound of the order search (branch and bound on catalog fuel)"}
  portfolio:
    description: "multi-start portfolio (beyond the paper): per (mission, seed), SCP from more warm starts at the seed's selected t_f; corridors across seeds and candidates; the best-of-portfolio catalog results/portfolio.parquet (Table III stays the paper-protocol catalog)"
    type: object
    additionalProperties: false
    default: {}
    properties:
      enabled: {type: boolean, default: true, description: "false: the paper's protocol alone (one BO warm start per seed, sweep from the first grid time)"}
      candidates:
        type: array
        uniqueItems: true
        items: {type: string, enum: [line, bo_at_selected, gp_minima, reverse, sobol]}
        default: [line, bo_at_selected, gp_minima, reverse, sobol]
        description: "line: the straight chord; bo_at_selected: a new BO warm start at the selected t_f; gp_minima: distinct low-J trials of the seed's own BO history; reverse: the reverse mission's selected hop of the seed, flown backwards; sobol: distinct low-J points of a seed-scrambled Sobol design over the BO box"
      gp_minima: {type: integer, minimum: 0, default: 2, description: "number of distinct BO trials (besides the best) solved"}
      sobol_points: {type: integer, minimum: 1, default: 128, description: "candidate sobol: Sobol design size (a power of 2), J_BO evaluated at the selected t_f on each"}
      sobol_minima: {type: integer, minimum: 0, default: 3, description: "candidate sobol: the design's best point and its distinct minima, this many solved"}
      min_separation_km: {type: number, exclusiveMinimum: 0, default: 3.0, description: "distinct trials: their Bezier control points at least this far apart, km"}
      corridor_km: {type: number, exclusiveMinimum: 0, default: 1.5, description: "corridors: mid-arc points of found hops grouped by single linkage at this distance, km"}
      seeds:
        description: "seeds whose (mission, seed) runs the candidates (null = every seed); every seed's selected hop counts as a candidate regardless"
        type: ["array", "null"]
        items: {type: integer, minimum: 0}
        uniqueItems: true
        default: null
      screen_intervals:
        description: "coarse screen: null = every candidate solved at scp.n_intervals (the protocol without a screen); an integer N_c (2 <= N_c < scp.n_intervals, e.g. 100) = every candidate first solved at N_c, grouped into corridors with the hops already finished at that t_f (the seed's selected hop, earlier finishes of the job); a corridor holding one is not solved again, of every other the cheapest converged coarse candidate is finished at scp.n_intervals (screen_finish; the next cheapest when that one is not found); the others keep rows of status screened (screen_fuel_kg, never a number downstream)"
        type: ["integer", "null"]
        minimum: 2
        default: null
      screen_finish: {type: string, enum: [start, coarse], default: start, description: "with screen_intervals: the start of a corridor's solve at scp.n_intervals. start = the candidate's own warm start (the row is the unscreened protocol's solve of that candidate); coarse = its coarse solution interpolated onto the fine grid (cubic Hermite positions and velocities, linear log-mass: fewer iterations, but it can settle in a dearer optimum of the same corridor)"}
  corridor_sweep:
    description: "corridor sweeps (beyond the paper; needs portfolio.enabled): every portfolio corridor flown over the whole t_f grid from its cheapest found hop, and the mission's multi-start front (results/portfolio_envelope.parquet)"
    type: object
    additionalProperties: false
    default: {}
    properties:
      enabled: {type: boolean, default: true, description: "false: no corridor sweeps (the best-of-portfolio catalog is then the cheapest found hop at the seeds' selected t_f)"}
      selection: {type: string, enum: [selected_tf, utopia], default: selected_tf, description: "best-of-portfolio rule: selected_tf = the cheapest found hop at the seeds' selected t_f (the catalog's flight time; candidates and corridor-sweep rows at that t_f); utopia = the paper's utopia point (eq. utopia) of the multi-start front (at each t_f the cheapest found hop of any corridor)"}
      paper_starts: {type: boolean, default: false, description: "formulation continuation: one more solve at every grid t_f, from the paper formulation's hop of the ablation seed at that t_f (rule paper_optimize), in the config's formulation and audited (rows paper_start, corridor -1); needs enabled"}
      repair_rounds: {type: integer, minimum: 0, default: 0, description: "front repair: rounds in which every hop of the mission's multi-start front (per grid t_f the cheapest found hop) is solved again at the neighbouring grid times, time-rescaled and audited (rows front_repair); a round with nothing new to solve ends it; 0: none; needs enabled"}
  missions_only:
    description: "partial reruns: restrict the per-(mission, seed) targets to these mission ids (null = all)"
    type: ["array", "null"]
    items: {type: string, pattern: "^M[0-9]{2}$"}
    minItems: 1
    uniqueItems: true
    default: null
  seeds_only:
    description: "partial reruns: restrict the per-(mission, seed) targets to these seeds (null = all)"
    type: ["array", "null"]
    items:
      anyOf:
        - {type: integer, minimum: 0}
        - {type: string, pattern: "^[0-9]+$", description: "--config seeds_only='[3]' passes strings"}
    minItems: 1
    uniqueItems: true
    default: null
required: [data, sites_km, missions]
