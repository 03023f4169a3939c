"""Nonlinear dynamics of synchronized manipulators, the second seed (`scripts/analyze.sh`).

Offline integration, Poincare sections, bifurcation sweeps, Lyapunov exponents and regimes:

config    a case's fields and ranges, per-point values of a sweep
systems   closed loops (planar arm + Stribeck friction + a paper controller), batched or by Pinocchio
integrate batched RK4 with complex-step tangent and events; DOP853 for one point
regimes   period-n / quasi-periodic / chaotic from the section, lambda_1 and the FFT
lyapunov  Benettin/QR spectrum on Pinocchio's derivatives; per-joint Rosenstein (nolds)
floquet   a period-n orbit's monodromy matrix (complex step) and multipliers: which bifurcation ends it
point     one case in full;  sweep  chunks on a local pool or a Dask cluster, resumable
plots     figures;  cli  the command line
"""
