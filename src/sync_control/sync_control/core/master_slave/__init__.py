"""The controllers of the nonlinear-dynamics paper on synchronized manipulators, in continuous time.

Each is a small pure class: its gains, the size of its own state xi, `torque` (tau from the arm's
q, q', xi and the goal or master) and `rate` (xi'). Arrays broadcast over leading batch axes, so the
same code drives one graph agent (`core.laws.master_slave`) and a batch of sweep points
(`sync_tools.analysis`). Each class states its error convention: the paper's (11) and (23)-(24)
use opposite signs.
"""
