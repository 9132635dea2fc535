"""Flying a hop: the rotating-frame equations of motion and their open-loop propagation (``propagation``),
and the closed-loop tracker that the Monte Carlo, the model-error study and the benchmarks fly
(``tracker``)."""
