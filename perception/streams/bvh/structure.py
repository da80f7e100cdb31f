"""A humanoid found in a BVH hierarchy by its structure (legs, spine, arms, head), names only as hints."""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from perception.errors import MalformedInputError
from perception.streams.bvh.parse import BvhSkeleton

__all__ = ["ALIASES", "Humanoid", "Limb", "find_humanoid", "name_side"]

# Name hints (lower case, fragments of a joint name with its namespace dropped). The structure decides which
# joint is which; these only break ties where the structure cannot (which child of the chest is the neck,
# which joint of the neck chain is the head, twist bones inside a limb chain, fingers, left and right).
ALIASES: dict[str, tuple[str, ...]] = {
    "neck": ("neck",),
    "head": ("head",),
    "head_end": ("end", "top", "nub", "site", "tip"),
    "twist": ("twist", "roll"),
    "middle": ("middle", "mid"),
    "thumb": ("thumb",),
    "elbow": ("elbow", "forearm", "lowerarm", "lowarm", "radius"),
    "knee": ("knee", "shin", "calf", "lowerleg", "lowleg", "tibia"),
    "left": ("left", "l"),
    "right": ("right", "r"),
}
_MIN_LIMB = 3  # joints in a leg (hip, knee, ankle) or an arm (shoulder, elbow, wrist), at least
# Search bounds, so that no hierarchy (up to the joint limit) makes the search slow: joints tried as the
# pelvis, joints walked up the spine, joints of a limb's chain looked at, children of one joint paired.
_MAX_PELVIS_TRIES, _MAX_SPINE, _MAX_LIMB_CHAIN, _MAX_PAIR = 16, 64, 64, 8
_TOKEN = re.compile(r"[A-Z]+(?![a-z])|[A-Z]?[a-z]+|[0-9]+")


def _bare(name: str) -> str:
    """The name without a namespace (``mixamorig:``, ``Character1_``-style pipes)."""
    return name.split(":")[-1].split("|")[-1]


def _canonical(name: str) -> str:
    return re.sub(r"[\s_.\-]", "", _bare(name)).lower()


def name_side(name: str) -> int:
    """+1 if a joint name says left, -1 if right, 0 if neither (``LeftArm``, ``Hand_L``, ``Bip01 L Foot``).

    Args:
        name: The joint name as in the file.

    Returns:
        The side.
    """
    bare = _bare(name)
    low = bare.lower()
    toks = [t.lower() for t in _TOKEN.findall(bare)]
    left = any(t in ALIASES["left"] for t in toks) or low.startswith("left") or low.endswith("left")
    right = any(t in ALIASES["right"] for t in toks) or low.startswith("right") or low.endswith("right")
    return int(left) - int(right)


def _has(name: str, key: str) -> bool:
    c = _canonical(name)
    return any(h in c for h in ALIASES[key])


@dataclass(frozen=True)
class Limb:
    """One arm or leg: its joints in order from the trunk, and the three (four) that the Kinect joints use.

    Attributes:
        chain: Joint indices from the first joint below the trunk to the end of the limb's main chain.
        upper: Shoulder or hip joint index.
        middle: Elbow or knee.
        lower: Wrist or ankle.
        end: Toe joint of a leg (None without one); unused for arms.
        side: +1 left, -1 right, 0 if the names do not say.
    """

    chain: tuple[int, ...]
    upper: int
    middle: int
    lower: int
    end: int | None
    side: int


@dataclass(frozen=True)
class Humanoid:
    """Where the body parts are in a hierarchy.

    Attributes:
        pelvis: The joint where the legs and the spine branch (Kinect SpineBase).
        chest: The joint where the arms branch.
        neck: Neck base (Kinect SpineShoulder).
        head: The head joint.
        spine: Joint indices from the pelvis to the neck, both included.
        arms: The two arms, in no particular order until sides are resolved.
        legs: The two legs, likewise.
        middle: Middle-finger base of each arm (index into ``arms``), if a joint is named so.
        thumb: Thumb base of each arm, if named so.
    """

    pelvis: int
    chest: int
    neck: int
    head: int
    spine: tuple[int, ...]
    arms: tuple[Limb, Limb]
    legs: tuple[Limb, Limb]
    middle: tuple[int | None, int | None]
    thumb: tuple[int | None, int | None]


class _Tree:
    def __init__(self, bvh: BvhSkeleton) -> None:
        n = len(bvh.names)
        self.bvh = bvh
        self.children: list[list[int]] = [[] for _ in range(n)]
        for j, p in enumerate(bvh.parents):
            if p >= 0:
                self.children[p].append(j)
        # File order is a pre-order walk (parents first), so one reverse pass gives heights and sizes: O(J).
        self.height = np.ones(n, dtype=np.int64)
        self.size = np.ones(n, dtype=np.int64)
        for j in range(n - 1, 0, -1):
            p = bvh.parents[j]
            self.height[p] = max(self.height[p], self.height[j] + 1)
            self.size[p] += self.size[j]
        self.rest = np.zeros((n, 3))  # rest-pose positions (all rotations zero): the bone lengths
        for j in range(n):
            p = bvh.parents[j]
            self.rest[j] = bvh.offsets[j] + (self.rest[p] if p >= 0 else 0.0)

    def main_chain(self, j: int, limit: int = _MAX_LIMB_CHAIN) -> list[int]:
        """``j`` and then, repeatedly, the child with the longest chain below it (ties: larger subtree)."""
        out = [j]
        while self.children[out[-1]] and len(out) < limit:
            out.append(max(self.children[out[-1]], key=lambda c: (self.height[c], self.size[c], -c)))
        return out

    def seg(self, a: int, b: int) -> float:
        return float(np.linalg.norm(self.rest[b] - self.rest[a]))


def _middle_named(names: list[str], chain: list[int]) -> int | None:
    """Index in ``chain`` of the one inner joint whose name says elbow or knee (``LeftForeArm``, ``lknee``).

    A bare ``Leg`` (``LeftLeg``, ``mixamorig:RightLeg``) is the knee of the CMU, Mixamo and HumanIK rigs.
    None where no joint, or more than one, is named so.
    """
    hits = []
    for k in range(1, len(chain) - 1):
        c = _canonical(names[chain[k]])
        core = re.sub(r"^(left|right|l|r)|(left|right|l|r)$", "", c)
        if _has(names[chain[k]], "elbow") or _has(names[chain[k]], "knee") or core == "leg":
            hits.append(k)
    return hits[0] if len(hits) == 1 else None


def _limb_options(tree: _Tree, start: int) -> list[Limb]:
    """Readings of the limb beginning at ``start`` (shoulder/elbow/wrist or hip/knee/ankle), best first.

    The middle joint is the one a name calls elbow or knee if exactly one does; otherwise the joint that
    joins the two longest adjacent bones of the chain (upper arm and forearm, thigh and shin), unless its
    upper joint would lie on the trunk joint (zero OFFSETs between them), then the other inner joints by the
    same measures. Twist bones are skipped.
    """
    names = tree.bvh.names
    chain = [j for j in tree.main_chain(start) if not _has(names[j], "twist")]
    if len(chain) < _MIN_LIMB:
        return []
    base = tree.bvh.parents[start]
    pts = [base, *chain]
    seg = [tree.seg(pts[k], pts[k + 1]) for k in range(len(chain))]  # seg[k]: into chain[k]
    scored = [(min(seg[k], seg[k + 1]), -k, k) for k in range(1, len(chain) - 1)]
    scored = [x for x in scored if x[0] > 0]
    scored.sort(reverse=True)
    order = [k for _, _, k in scored]
    named = _middle_named(names, chain)
    if named is not None and named in order:
        order.remove(named)
        order.insert(0, named)
    else:
        # A shoulder (hip) joint never sits on the trunk joint itself: where the OFFSETs from the trunk to
        # the upper joint are all zero (a CMU rig's LeftShoulder at Spine1), it is a clavicle's base.
        order.sort(key=lambda e: sum(seg[:e]) < 0.1 * seg[e])
    out = []
    for e in order:
        votes = sum(name_side(names[j]) for j in chain[: e + 2])
        side = int(np.sign(votes))
        end = chain[e + 2] if e + 2 < len(chain) else None
        out.append(Limb(tuple(chain), chain[e - 1], chain[e], chain[e + 1], end, side))
    return out


def _limb(tree: _Tree, start: int) -> Limb | None:
    """The best reading of the limb beginning at ``start`` (see :func:`_limb_options`), None if none."""
    options = _limb_options(tree, start)
    return options[0] if options else None


def _mirror_side(a: str, b: str) -> int:
    """+1 if joint name ``a`` is the left one of the pair ``a``/``b``, -1 if the right one, 0 if unknown.

    The names must be the same but for one ``l``/``r`` (``left``/``right``) in the same place:
    ``lshoulder``/``rshoulder``, ``hand.l``/``hand.r``.
    """
    x, y = _bare(a).lower(), _bare(b).lower()
    i = 0
    while i < min(len(x), len(y)) and x[i] == y[i]:
        i += 1
    k = 0
    while k < min(len(x), len(y)) - i and x[len(x) - 1 - k] == y[len(y) - 1 - k]:
        k += 1
    pair = (x[i : len(x) - k], y[i : len(y) - k])
    return {("l", "r"): 1, ("r", "l"): -1, ("left", "right"): 1, ("right", "left"): -1}.get(pair, 0)


def _sided(tree: _Tree, a: Limb, b: Limb) -> tuple[Limb, Limb]:
    """The pair with sides from names that differ only by l/r where the names alone did not tell."""
    if a.side * b.side == -1:
        return a, b
    names = tree.bvh.names
    votes = sum(_mirror_side(names[x], names[y]) for x, y in zip(a.chain, b.chain, strict=False))
    if votes == 0:
        return a, b
    s = int(np.sign(votes))
    return replace(a, side=s), replace(b, side=-s)


def _dissimilarity(tree: _Tree, a: Limb, b: Limb) -> float:
    """How far two limbs are from mirror images (bone lengths and shape); 0 for an exact mirror."""
    la = [tree.seg(a.chain[0], a.upper), tree.seg(a.upper, a.middle), tree.seg(a.middle, a.lower)]
    lb = [tree.seg(b.chain[0], b.upper), tree.seg(b.upper, b.middle), tree.seg(b.middle, b.lower)]
    total = sum(la) + sum(lb) + 1e-12
    shape = abs(int(tree.height[a.chain[0]]) - int(tree.height[b.chain[0]])) + (a.side == b.side != 0)
    return sum(abs(x - y) for x, y in zip(la, lb, strict=True)) / total + 0.1 * shape


def _pair(tree: _Tree, starts: list[int]) -> tuple[tuple[Limb, Limb], list[int]] | None:
    """The most mirror-like pair of limbs among children ``starts``, and the children left over."""
    tall = sorted((s for s in starts if tree.height[s] >= _MIN_LIMB), key=lambda s: -tree.height[s])
    limbs = {s: _limb(tree, s) for s in tall[:_MAX_PAIR]}
    cands = [(s, lb) for s, lb in limbs.items() if lb is not None]
    best = None
    for i in range(len(cands)):
        for k in range(i + 1, len(cands)):
            d = _dissimilarity(tree, cands[i][1], cands[k][1])
            if best is None or d < best[0]:
                best = (d, cands[i], cands[k])
    if best is None:
        return None
    used = {best[1][0], best[2][0]}
    return _sided(tree, best[1][1], best[2][1]), [s for s in starts if s not in used]


def _chest(tree: _Tree, start: int) -> tuple[int, tuple[Limb, Limb], int] | None:
    """Walk up the spine from ``start`` to the first joint where two arms and a neck branch."""
    names = tree.bvh.names
    for j in tree.main_chain(start, _MAX_SPINE):
        kids = tree.children[j]
        if len(kids) < 3:
            continue
        # The neck is the child its name says (if any), else the one left when the arms are paired.
        named = [c for c in kids if _has(names[c], "neck") or _has(names[c], "head")]
        pool = [c for c in kids if c not in named[:1]] if named else kids
        found = _pair(tree, pool)
        if found is None:
            continue
        arms, rest = found
        neck = named[0] if named else (max(rest, key=lambda c: tree.height[c]) if rest else None)
        if neck is not None:
            return j, arms, neck
    return None


def _head(tree: _Tree, chest: int, neck_child: int) -> tuple[int, int]:
    """(neck base, head joint) from the neck chain that leaves the chest at ``neck_child``."""
    names = tree.bvh.names
    chain = tree.main_chain(neck_child)
    while len(chain) > 1 and _has(names[chain[-1]], "head_end"):
        chain.pop()
    named = [j for j in chain if _canonical(names[j]).endswith("head")]
    if named:
        head = named[-1]
    else:
        branching = [j for j in chain if len(tree.children[j]) >= 2]
        head = branching[0] if branching else chain[-1]
    neck = chest if head == chain[0] else chain[0]
    return neck, head


def _finger(tree: _Tree, wrist: int, key: str) -> int | None:
    """The first joint below the wrist (breadth first) whose name says ``key`` (middle finger, thumb).

    A metacarpal base inside the palm (``LeftInHandMiddle`` of Perception Neuron rigs, ``...Metacarpal``) is
    passed over for its child of the same finger, the knuckle.
    """
    names = tree.bvh.names
    queue = list(tree.children[wrist])
    for j in queue:
        if _has(names[j], key):
            if any(w in _canonical(names[j]) for w in ("inhand", "metacarpal", "carpal")):
                knuckle = [c for c in tree.children[j] if _has(names[c], key)]
                if knuckle:
                    return knuckle[0]
            return j
        queue.extend(tree.children[j])
    return None


def _describe(tree: _Tree) -> str:
    bvh = tree.bvh
    branches = [j for j in range(len(bvh.names)) if len(tree.children[j]) >= 2]
    listed = ", ".join(f"{bvh.names[j]!r} ({len(tree.children[j])} children)" for j in branches[:6])
    more = f" and {len(branches) - 6} more" if len(branches) > 6 else ""
    return (
        f"the file has {len(bvh.names)} joints under {bvh.names[0]!r}, the longest chain "
        f"{int(tree.height[0])} joints, branching at {listed + more if branches else 'no joint'}"
    )


def find_humanoid(bvh: BvhSkeleton, path: str | Path) -> Humanoid:
    """Find the pelvis, spine, head, arms and legs of a BVH hierarchy by its structure.

    The pelvis is the joint nearest the root where two mirror-image limbs of at least three joints (the
    legs) and a spine branch; up the spine, the chest is the first joint where two more mirror-image limbs
    (the arms) and the neck branch. In each limb the elbow (knee) joins its two longest adjacent bones, so a
    clavicle (``LeftShoulder`` in CMU and Mixamo, ``LeftCollar`` elsewhere) or a hip joint before the limb
    is recognised as such. Left and right come from the names where they say so (see :func:`name_side`).

    Args:
        bvh: The parsed hierarchy (motion not needed).
        path: The file, for the error message.

    Returns:
        The body parts (limb sides from names; 0 where names do not tell).

    Raises:
        MalformedInputError: No humanoid structure; the message says what is missing and what the file has.
    """
    tree = _Tree(bvh)
    where = f"{path}:{bvh.lines[0] if bvh.lines else 1}"
    missing = "two legs and a spine branching from one joint (the pelvis)"
    # Breadth-first from the root: the first joint that works is the pelvis.
    queue, tries = [0], 0
    for j in queue:
        queue.extend(tree.children[j])
        kids = [c for c in tree.children[j] if tree.height[c] >= 2]
        if len(kids) < 3:
            continue
        tries += 1
        if tries > _MAX_PELVIS_TRIES:
            break
        for spine_start in sorted(kids, key=lambda c: -tree.size[c])[:_MAX_PAIR]:
            chest = _chest(tree, spine_start)
            if chest is None:
                up_from = f"up the spine from {bvh.names[j]!r}"
                missing = f"two arms and a neck branching from one joint {up_from} (the chest)"
                continue
            legs = _pair(tree, [c for c in tree.children[j] if c != spine_start])
            if legs is None:
                continue
            c, arms, neck_child = chest
            neck, head = _head(tree, c, neck_child)
            spine = [neck]
            while spine[-1] != j:
                spine.append(bvh.parents[spine[-1]])
            return Humanoid(
                pelvis=j, chest=c, neck=neck, head=head, spine=tuple(spine[::-1]), arms=arms, legs=legs[0],
                middle=(_finger(tree, arms[0].lower, "middle"), _finger(tree, arms[1].lower, "middle")),
                thumb=(_finger(tree, arms[0].lower, "thumb"), _finger(tree, arms[1].lower, "thumb")),
            )  # fmt: skip
    raise MalformedInputError(f"{where}: no humanoid skeleton found: no {missing}; {_describe(tree)}")
