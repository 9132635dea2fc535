$schema: "https://json-schema.org/draft/2020-12/schema"
type: object
additionalProperties: false
description: >
  the paper's published numbers, cited by section, for the side-by-side tables (data, not settings;
  config/paper.yaml)
properties:
  table3:
    type: object
    description: "Sec. IV-A Table III: mission id -> row (std 0.0 where the paper prints a bare value)"
    propertyNames: {pattern: "^M[0-9]{2}$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [pair, d_km, tf_h, tf_std_h, fuel_kg, fuel_std_kg, dv_scp_ms, dv_bal_ms, delta_pct, iterations]
      properties:
        pair: {type: string}
        d_km: {type: number, description: chord, km}
        tf_h: {type: number, description: "selected flight time, seed mean, h"}
        tf_std_h: {type: number, minimum: 0, description: "seed std, h"}
        fuel_kg: {type: number, description: "fuel, seed mean, kg"}
        fuel_std_kg: {type: number, minimum: 0, description: "seed std, kg"}
        dv_scp_ms: {type: number, description: "v_ex ln(m_wet/m_f), m/s"}
        dv_bal_ms: {type: number, description: "flat-body ballistic 2 sqrt(g_s d), m/s"}
        delta_pct: {type: number, description: "(dv_scp/dv_bal - 1) 100"}
        iterations: {type: number, description: SCP iterations at the selected t_f, seed mean}
  catalog: {type: object, description: "Sec. IV-A summary figures"}
  warmstart: {type: object, description: "Sec. III-A warm-start characterization"}
  ablation: {type: object, description: "Sec. IV-B warm-start ablation"}
  seeds: {type: object, description: "Sec. IV-C seed sensitivity"}
  reprojection: {type: object, description: "Sec. IV-A re-projection pass (M06)"}
  montecarlo: {type: object, description: "Sec. IV-D closed-loop Monte Carlo"}
  perturbation: {type: object, description: "Sec. IV-D target perturbation"}