"""Emotional gestures from the LMA triangle (thesis 3.4.2.1): genes -> plan -> twin servos -> measured LMA.

Design, the genome table and every repair: docs/gestures.md.
"""

from seamless_sim.gestures.collision import CollisionChecker, park_ball, robot_geom_mask
from seamless_sim.gestures.genome import (
    GENE_NAMES,
    GENES_PER_CHROMOSOME,
    GENOME_LOWER,
    GENOME_NAMES,
    GENOME_UPPER,
    LMA_AXES,
    MOODS,
    centroid_to_robot,
    check_genome,
    check_mood,
    clip_genome,
    genome_from_dict,
    genome_to_dict,
)
from seamless_sim.gestures.library import load_library, save_library
from seamless_sim.gestures.perform import (
    GestureEvaluator,
    GestureFeatures,
    GestureResult,
    perform_gesture,
    summarize_features,
)
from seamless_sim.gestures.plan import (
    GestureConfig,
    GesturePlan,
    InfeasibleGestureError,
    plan_gesture,
)
from seamless_sim.gestures.render import render_gesture, render_segments
from seamless_sim.gestures.sampling import random_genome, symmetric_genome
from seamless_sim.gestures.style import MOOD_STYLES, MoodStyle


__all__ = [
    "GENES_PER_CHROMOSOME",
    "GENE_NAMES",
    "GENOME_LOWER",
    "GENOME_NAMES",
    "GENOME_UPPER",
    "LMA_AXES",
    "MOODS",
    "MOOD_STYLES",
    "CollisionChecker",
    "GestureConfig",
    "GestureEvaluator",
    "GestureFeatures",
    "GesturePlan",
    "GestureResult",
    "InfeasibleGestureError",
    "MoodStyle",
    "centroid_to_robot",
    "check_genome",
    "check_mood",
    "clip_genome",
    "genome_from_dict",
    "genome_to_dict",
    "load_library",
    "park_ball",
    "perform_gesture",
    "plan_gesture",
    "random_genome",
    "render_gesture",
    "render_segments",
    "robot_geom_mask",
    "save_library",
    "summarize_features",
    "symmetric_genome",
]
