"""Neural-network inverse kinematics of the Seamless arms, refined by damped least squares.

``solve(arm, pos, rot=None, q_seed=None)`` is the public entry point; importing this
package does not import torch. Data, network, refinement, restarts, the multi-solution problem and the
measured figures: docs/ik.md.
"""

from __future__ import annotations

from seamless_sim.ik.solver import IKResult, Solver, default_solver, solve

__all__ = ["IKResult", "Solver", "default_solver", "solve"]
