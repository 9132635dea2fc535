"""Validation studies of the hop catalog (paper Sec. IV-B to IV-D): warm-start ablation, seed
sensitivity, closed-loop Monte Carlo, target perturbation and the clearance re-projection pass."""
