# Settings of the bilobed-body examples: a 4 km body needs a smaller glide radius, trust region and warm-start
# box than Eros (33 km); N = 60 intervals and a short BO budget keep each hop to seconds.  Every key not named
# here is the packaged schema's default (src/hoplib/schemas/config.schema.yaml).
scp:
  n_intervals: 60            # node intervals N
  glide_radius_km: 0.2       # km around each site where the glide cone replaces the clearance constraint
  trust_init_km: 1.0         # km
  trust_max_km: 2.0          # km
  trust_rule: scvx
  keep_active_points: true
warmstart:
  n_nodes: 60
  n_trials: 12               # GP-BO evaluations
  n_startup_trials: 6
  control_box_km: 3.0        # Bezier control point P1 in [-3, 3]^3 km
