"""The project's benchmarks, outside the packages a user installs to run the stack.

`bench`, scripts/bench.sh, times the graph against `floor`, the same hops with no work. `plants`
times the plants, `bags` the recorder and replay, and `analysis`, analyze.sh bench, the
nonlinear-dynamics sweeps.
"""
