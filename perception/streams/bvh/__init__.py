"""BVH motion capture mapped onto the 25 Kinect V2 joints, as a virtual Kinect in front of the actor sees it.

:func:`read_bvh_arrays` parses a BVH file as a stream (:mod:`.parse`), finds the humanoid in its hierarchy by
structure with joint names as hints (:mod:`.structure`), runs forward kinematics for the joints it needs
(:mod:`.kinematics`) and returns Kinect joints in a camera frame (:mod:`.reader`);
:func:`perception.read_skeleton` calls it for ``.bvh`` files. Conventions, units and limits:
``docs/body_sources_bvh.md``.
"""

from perception.streams.bvh.kinematics import forward_kinematics, joint_positions
from perception.streams.bvh.parse import MAX_FRAMES, MAX_JOINTS, MAX_VALUES, BvhSkeleton, parse_bvh, read_bvh
from perception.streams.bvh.reader import (
    NOMINAL_LEG,
    NOMINAL_STATURE,
    UNITS,
    BvhUnitsWarning,
    read_bvh_arrays,
)
from perception.streams.bvh.structure import ALIASES, Humanoid, Limb, find_humanoid

__all__ = [
    "ALIASES",
    "MAX_FRAMES",
    "MAX_JOINTS",
    "MAX_VALUES",
    "NOMINAL_LEG",
    "NOMINAL_STATURE",
    "UNITS",
    "BvhSkeleton",
    "BvhUnitsWarning",
    "Humanoid",
    "Limb",
    "find_humanoid",
    "forward_kinematics",
    "joint_positions",
    "parse_bvh",
    "read_bvh",
    "read_bvh_arrays",
]
