"""Neural-network inverse kinematics of the Seamless arms, refined by damped least squares.

``solve(arm, pos, rot=None, q_seed=None)`` is the public entry point (SPEC.md section 7). Importing this
package does not import torch: torch is loaded on the first solve (to read the checkpoint with
``torch.load(..., weights_only=True)``) and by the training code.

How it works:

1. **Data** (``data``): joint angles drawn uniformly within the limits, half of them kept only when the hand
   lands in front of the chest (the gesture workspace, robot frame), FK -> (position, orientation).
2. **Network** (``model``, ``train``): an MLP maps position + 6D rotation (or position alone, with an
   orientation flag of 0) to ``heads`` hypotheses of the six angles, each as (sin, cos) pairs.
3. **Refinement** (``refine``): batched Levenberg-Marquardt on the analytic Jacobian, clipped to the joint
   limits, joints resting on a limit dropped from the step; full-pose, position-only and
   preferred-orientation (null-space) modes.
4. **Restarts** (``solver``): starts are tried in the order seed, network hypotheses (best FK first), fixed
   well-spread configurations, until one reaches the target; the best residual is kept otherwise.

The multi-solution problem, deliberately: a pose of this arm has up to eight joint solutions (elbow swivel
x shoulder x wrist branch, fewer within the limits) and a position has a three-dimensional family. A
single-output regressor averages branches into a pose that reaches none. The network therefore has several
heads trained winner-takes-all (each sample only corrects the head closest to it, plus a small share for
all heads so that none starves), so the heads specialise on branches; FK ranks the hypotheses at run
time. The seed is not a network input: it is the first start of the refinement, and damped
least-squares steps are minimum-norm steps, so a reachable target is solved on the seed's branch, near
the seed. Conditioning the network on a seed was the alternative; it must learn the discontinuous
"nearest branch" map for every seed and brings nothing the seeded refinement does not already give.

The right arm is solved as the mirrored left-arm problem (``kinematics.mirror_pose`` for the target,
``MIRROR_SIGN`` for seeds and answers). The mirror is an isometry that maps the right arm's kinematics and
limits exactly onto the left's, so a second network would learn the same function; errors are the same
on mirrored targets (tested).

Measured figures are in ``docs/ik.md``.
"""

from __future__ import annotations

from seamless_sim.ik.solver import IKResult, Solver, default_solver, solve

__all__ = ["IKResult", "Solver", "default_solver", "solve"]
