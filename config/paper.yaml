# The paper's published numbers (reference data, not settings): the side-by-side tables, figures and the
# tour report compare the measured values with these.  Validated by src/hoplib/schemas/paper.schema.yaml;
# the rules that print a comparison take this file as an input.
table3:                           # Sec. IV-A, Table III (10 seeds); *_std 0.0 where the paper prints a bare value
  M01: {pair: P1->P2, d_km: 17.6, tf_h: 4.00, tf_std_h: 0.0,  fuel_kg: 1.434, fuel_std_kg: 0.0,   dv_scp_ms: 12.4, dv_bal_ms: 21.0, delta_pct: -41.0, iterations: 2.0}
  M02: {pair: P1->P3, d_km: 15.2, tf_h: 1.88, tf_std_h: 0.24, fuel_kg: 1.453, fuel_std_kg: 0.328, dv_scp_ms: 12.6, dv_bal_ms: 19.5, delta_pct: -35.5, iterations: 4.8}
  M03: {pair: P1->P4, d_km: 9.8,  tf_h: 1.50, tf_std_h: 0.0,  fuel_kg: 1.779, fuel_std_kg: 0.001, dv_scp_ms: 15.4, dv_bal_ms: 15.7, delta_pct: -1.7,  iterations: 6.7}
  M04: {pair: P1->P5, d_km: 11.8, tf_h: 4.50, tf_std_h: 0.0,  fuel_kg: 1.782, fuel_std_kg: 0.0,   dv_scp_ms: 15.4, dv_bal_ms: 17.2, delta_pct: -10.4, iterations: 7.0}
  M05: {pair: P2->P3, d_km: 32.7, tf_h: 4.00, tf_std_h: 0.0,  fuel_kg: 1.486, fuel_std_kg: 0.0,   dv_scp_ms: 12.9, dv_bal_ms: 28.7, delta_pct: -55.1, iterations: 2.0}
  M06: {pair: P2->P4, d_km: 26.7, tf_h: 3.55, tf_std_h: 0.60, fuel_kg: 1.602, fuel_std_kg: 0.089, dv_scp_ms: 13.9, dv_bal_ms: 25.9, delta_pct: -46.4, iterations: 11.6}
  M07: {pair: P2->P5, d_km: 18.2, tf_h: 4.00, tf_std_h: 0.0,  fuel_kg: 1.284, fuel_std_kg: 0.0,   dv_scp_ms: 11.1, dv_bal_ms: 21.4, delta_pct: -48.0, iterations: 8.0}
  M08: {pair: P3->P4, d_km: 8.7,  tf_h: 1.50, tf_std_h: 0.0,  fuel_kg: 1.475, fuel_std_kg: 0.001, dv_scp_ms: 12.8, dv_bal_ms: 14.8, delta_pct: -13.5, iterations: 11.3}
  M09: {pair: P3->P5, d_km: 21.2, tf_h: 2.20, tf_std_h: 0.11, fuel_kg: 1.072, fuel_std_kg: 0.009, dv_scp_ms: 9.3,  dv_bal_ms: 23.1, delta_pct: -59.8, iterations: 3.0}
  M10: {pair: P4->P5, d_km: 16.6, tf_h: 2.50, tf_std_h: 0.0,  fuel_kg: 1.668, fuel_std_kg: 0.0,   dv_scp_ms: 14.5, dv_bal_ms: 20.4, delta_pct: -29.3, iterations: 4.0}
  M11: {pair: P5->P4, d_km: 16.6, tf_h: 3.00, tf_std_h: 0.0,  fuel_kg: 1.624, fuel_std_kg: 0.0,   dv_scp_ms: 14.1, dv_bal_ms: 20.4, delta_pct: -31.1, iterations: 3.0}
  M12: {pair: P5->P3, d_km: 21.2, tf_h: 3.50, tf_std_h: 0.0,  fuel_kg: 1.432, fuel_std_kg: 0.0,   dv_scp_ms: 12.4, dv_bal_ms: 23.1, delta_pct: -46.3, iterations: 2.0}
  M13: {pair: P5->P2, d_km: 18.2, tf_h: 2.50, tf_std_h: 0.0,  fuel_kg: 0.964, fuel_std_kg: 0.002, dv_scp_ms: 8.3,  dv_bal_ms: 21.4, delta_pct: -61.0, iterations: 4.0}
  M14: {pair: P5->P1, d_km: 11.8, tf_h: 1.50, tf_std_h: 0.0,  fuel_kg: 1.831, fuel_std_kg: 0.036, dv_scp_ms: 15.9, dv_bal_ms: 17.2, delta_pct: -7.9,  iterations: 4.8}
  M15: {pair: P4->P3, d_km: 8.7,  tf_h: 2.50, tf_std_h: 0.0,  fuel_kg: 1.416, fuel_std_kg: 0.0,   dv_scp_ms: 12.3, dv_bal_ms: 14.8, delta_pct: -17.0, iterations: 14.0}
  M16: {pair: P4->P2, d_km: 26.7, tf_h: 3.50, tf_std_h: 0.0,  fuel_kg: 1.653, fuel_std_kg: 0.001, dv_scp_ms: 14.3, dv_bal_ms: 25.9, delta_pct: -44.7, iterations: 4.0}
  M17: {pair: P4->P1, d_km: 9.8,  tf_h: 1.50, tf_std_h: 0.0,  fuel_kg: 1.739, fuel_std_kg: 0.0,   dv_scp_ms: 15.1, dv_bal_ms: 15.7, delta_pct: -3.9,  iterations: 3.0}
  M18: {pair: P3->P2, d_km: 32.7, tf_h: 3.50, tf_std_h: 0.0,  fuel_kg: 1.413, fuel_std_kg: 0.0,   dv_scp_ms: 12.2, dv_bal_ms: 28.7, delta_pct: -57.3, iterations: 2.0}
  M19: {pair: P3->P1, d_km: 15.2, tf_h: 4.25, tf_std_h: 0.26, fuel_kg: 1.533, fuel_std_kg: 0.043, dv_scp_ms: 13.3, dv_bal_ms: 19.5, delta_pct: -32.0, iterations: 4.0}
  M20: {pair: P2->P1, d_km: 17.6, tf_h: 1.80, tf_std_h: 0.16, fuel_kg: 1.340, fuel_std_kg: 0.005, dv_scp_ms: 11.6, dv_bal_ms: 21.0, delta_pct: -44.9, iterations: 3.8}
catalog:                          # Sec. IV-A text
  mean_fuel_per_hop_kg: 1.50
  total_fuel_kg: 29.98
  total_fuel_std_kg: 0.33
  tour_missions: [M01, M05, M08, M10]
  tour_fuel_kg: 6.06
  tour_budget_pct: 20.2
  mean_dv_scp_ms: 13.0
  mean_dv_bal_ms: 20.8
  mean_reduction_pct: 34.0
  missions_cheaper_than_ballistic: 20
  iterations_median: 4.0
  iterations_mean: 5.2
  iterations_max: 19
  sweep_solves: 1800
  at_cap_pct: 1.8
  at_cap_cases: ["M08 at 2.0 h", "M10 at 4.5 h"]
  active_clearance_missions: 6
  min_clearance_m: 26.0           # single node of M06 on two seeds (open-loop audit)
  sweep_wall_min_per_mission: 5.8
  catalog_wall_h: 2.0
warmstart:                        # Sec. III-A (seed 0, 50 evaluations)
  clears_missions: 16
  line_max_penetration_km: 4.5
  bo_max_penetration_km: 0.92
  wall_s: 10.0
ablation:                         # Sec. IV-B (seed 0, selected t_f)
  line_failures: [M19]
  line_iterations_mean: 8.8
  bo_iterations_mean: 5.9
  bo_faster_or_equal_missions: 17
  fuel_mean_kg: 1.53
  m15_line_minus_bo_kg: 0.23
  m04_line_minus_bo_kg: -0.18
  m02_line_penetration_km: 4.3
seeds:                            # Sec. IV-C
  deterministic_missions: 16
  per_seed_total_min_kg: 29.68
  per_seed_total_max_kg: 30.58
  per_seed_spread_pct: 1.1
  per_seed_spread_excl_m02_outliers_pct: 0.4
  m02_over_top_seeds: [0, 3]
  m02_over_top_fuel_kg: 2.08
  m02_equatorial_fuel_kg: 1.30
  m02_basin_penalty_kg: 0.78
  m14_seed2_extra_kg: 0.11
reprojection:                     # Sec. IV-A (M06 dip)
  m06_dip_m: 26.0
  restore_iterations: 2
  restore_cost_g: 12.0
montecarlo:                       # Sec. IV-D
  runs_total: 100000
  miss_p997_m: 4.2
  miss_max_m: 5.0
  mission_mean_miss_min_m: 0.10
  mission_mean_miss_max_m: 3.4
  audit_min_clearance_m: 49.6     # all mission/seed pairs except M06
  m06_min_clearance_m: 25.6       # seed 8
  terminal_velocity_p997_mm_s: 72.0
  terminal_velocity_max_mm_s: 75.0
perturbation:                     # Sec. IV-D
  reoptimizations: 2000
  all_converge: true
  mean_max_fuel_dev_g: 8.6
  worst_fuel_dev_g: 44.6
