"""Headless guessing-game rollouts: N seeded episodes with a policy and a person population.

Thin entry point of ``seamless_sim.commands.rollout`` (the same as ``seamless-sim rollout``); see ``--help``.
"""

from seamless_sim.commands.rollout import main

if __name__ == "__main__":
    raise SystemExit(main())
