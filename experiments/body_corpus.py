r"""The labelled real-motion corpus for body mood: an index of clip ids, labels, splits and licences (no data).

Usage::

    .venv/bin/python experiments/body_corpus.py \\
        --bandai /work/data/bandai/dataset-1 --out experiments/data/body_corpus.json [--check]

``--bandai`` is the folder of ``dataset-1_{content}_{style}_{take}.bvh`` files of the Bandai Namco Research
Motiondataset 1 (public GitHub repository BandaiNamcoResearchInc/Bandai-Namco-Research-Motiondataset, CC BY-NC
4.0 since 2023-07-04, CC BY-NC-ND 4.0 before; (c) 2022 Bandai Namco Research Inc.). The index holds clip ids and
labels only: no motion, no excerpt. ``--check`` compares a freshly built index with the committed one and exits
1 on any difference.

Labels: styles mapped to the thesis' moods (happy -> positive; sad, angry -> negative; normal -> neutral, kept
apart). The styles proud (positive), not-confident and tired (negative) are indexed as ``extra`` material with
their mapped mood; persona styles (active, childish, chimpira, feminine, giant, masculinity, musical, old) are
left out. Split: the dataset does not say which of its three actors performed a clip, so whole contents
(motion types) are held out; the assignment below was fixed before any model was evaluated on it.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from perception.io import write_text  # noqa: E402

SOURCE = "bandai-namco-research-motiondataset-1"
LICENCE = {
    SOURCE: {
        "name": "CC BY-NC 4.0",
        "history": "the dataset's LICENSE file says 'Attribution-NonCommercial 4.0 International' since commit "
        "74ead3b (2023-07-04); before that, 'Attribution-NonCommercial-NoDerivatives 4.0 International'",
        "attribution": "Bandai Namco Research Motiondataset, (c) 2022 Bandai Namco Research Inc.; M. Kobayashi, "
        "C.-C. Liao, K. Inoue, S. Yojima, M. Takahashi, 'Motion Capture Dataset for Practical Use of AI-based "
        "Motion Editing and Stylization', arXiv:2306.08861 (2023)",
        "url": "https://github.com/BandaiNamcoResearchInc/Bandai-Namco-Research-Motiondataset",
        "use_here": "no file or excerpt committed; only clip ids, labels and parameters derived from the motion",
    }
}
CORE_STYLES = {"happy": "positive", "sad": "negative", "angry": "negative", "normal": "neutral"}
EXTRA_STYLES = {"proud": "positive", "not-confident": "negative", "tired": "negative"}
# Whole contents per split (fixed before any evaluation): test = two locomotion contents and one gesture,
# validation = one of each, training = the rest (walk has two takes; both stay in training). Contents performed
# only in the normal style are neutral material for training.
SPLIT_OF_CONTENT = {
    "walk": "train", "dash": "train", "walk-left": "train", "bow": "train", "byebye": "train",
    "walk-right": "validation", "guide": "validation",
    "walk-back": "test", "run": "test", "bye": "test",
    "call": "train", "punch": "train", "kick": "train", "slash": "train", "respond": "train",
    "dance-long": "train", "dance-short": "train",
}  # fmt: skip
_NAME = re.compile(r"^dataset-1_(?P<content>[a-z-]+)_(?P<style>[a-z-]+)_(?P<take>\d{3})\.bvh$")


def build_index(bandai: Path) -> dict:
    """The corpus index of the Bandai dataset-1 files in ``bandai`` (ids and labels only)."""
    clips = []
    for p in sorted(bandai.glob("dataset-1_*.bvh")):
        m = _NAME.match(p.name)
        if m is None:
            raise SystemExit(f"{p}: file name not of the form dataset-1_<content>_<style>_<take>.bvh")
        style = m["style"]
        if style not in CORE_STYLES and style not in EXTRA_STYLES:
            continue
        content = m["content"]
        if content not in SPLIT_OF_CONTENT:
            raise SystemExit(f"{p}: content {content!r} has no split; known: {', '.join(SPLIT_OF_CONTENT)}")
        clips.append({
            "id": p.stem,
            "source": SOURCE,
            "style": style,
            "mood": CORE_STYLES.get(style) or EXTRA_STYLES[style],
            "core": style in CORE_STYLES,
            "content": content,
            "take": int(m["take"]),
            "actor": None,
            "split": SPLIT_OF_CONTENT[content],
        })  # fmt: skip
    if not clips:
        raise SystemExit(f"{bandai}: no dataset-1_*.bvh files with the styles {', '.join(CORE_STYLES)}")
    counts: dict = {}
    for c in clips:
        key = f"{c['split']}/{c['style']}"
        counts[key] = counts.get(key, 0) + 1
    return {
        "description": "Labelled real-motion clips for body mood: ids and labels only (no data).",
        "group_by": "content",
        "group_reason": "the dataset names no actor per clip (three professional actors overall), so whole "
        "motion types are held out",
        "splits": {s: sorted({c for c, v in SPLIT_OF_CONTENT.items() if v == s}) for s in ("train", "validation", "test")},
        "mood_of_style": {**CORE_STYLES, **EXTRA_STYLES},
        "core_styles": sorted(CORE_STYLES),
        "extra_styles": sorted(EXTRA_STYLES),
        "licences": LICENCE,
        "counts": dict(sorted(counts.items())),
        "clips": clips,
    }  # fmt: skip


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bandai", type=Path, required=True, help="folder with the dataset-1_*.bvh files")
    ap.add_argument("--out", type=Path, default=ROOT / "experiments/data/body_corpus.json")
    ap.add_argument(
        "--check", action="store_true", help="compare with the committed index instead of writing"
    )
    args = ap.parse_args()
    index = build_index(args.bandai)
    text = json.dumps(index, indent=1) + "\n"
    if args.check:
        same = args.out.is_file() and args.out.read_text() == text
        print(f"{args.out}: {'up to date' if same else 'differs from a fresh index'}")
        return 0 if same else 1
    write_text(args.out, text)
    print(f"{len(index['clips'])} clips -> {args.out}")
    for k, v in index["counts"].items():
        print(f"  {k}: {v}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
