"""MkDocs hooks (``mkdocs.yml``): links from ``docs/`` to repository files outside it.

The guides link to result figures and scripts elsewhere in the repository (``../experiments/results/...png``),
which a clone's Markdown viewer follows but a built site cannot. Images are copied into the site under
``repo/`` and their links rewritten; links to other files outside ``docs/`` become the file's repository path
in code font. Every other link is checked by MkDocs as usual (``mkdocs build --strict``).
"""

from __future__ import annotations

import posixpath
import re
from pathlib import Path

from mkdocs.structure.files import File, Files

ROOT = Path(__file__).resolve().parents[1]
_LINK = re.compile(r"(?P<bang>!?)\[(?P<text>[^\]]*)\]\((?P<target>\.\./[^)\s#]+)(?P<anchor>#[^)\s]*)?\)")
_PREFIX = "repo/"


def _outside_target(page_src: Path, target: str) -> Path | None:
    """The repository file a ``../`` link of a docs page names, or None if it is inside docs/ or absent."""
    path = (page_src.parent / target).resolve()
    docs = (ROOT / "docs").resolve()
    if path.is_relative_to(docs) or not path.is_relative_to(ROOT) or not path.exists():
        return None
    return path


def on_files(files: Files, config) -> Files:
    """Add every image that a docs page links to outside docs/ as a site file under ``repo/``."""
    for page in [f for f in files if f.src_uri.endswith(".md") and f.abs_src_path]:
        text = Path(page.abs_src_path).read_text(encoding="utf-8")
        for m in _LINK.finditer(text):
            target = _outside_target(Path(page.abs_src_path), m["target"])
            if not m["bang"] or target is None or not target.is_file():
                continue
            uri = _PREFIX + target.relative_to(ROOT).as_posix()
            if files.get_file_from_path(uri) is None:
                files.append(File.generated(config, uri, abs_src_path=str(target)))
    return files


def on_page_markdown(markdown: str, page, config, files: Files) -> str:
    """Point image links at the copies; turn other links outside docs/ into repository paths."""
    src = Path(page.file.abs_src_path)

    def replace(m: re.Match) -> str:
        target = _outside_target(src, m["target"])
        if target is None:
            return m[0]  # inside docs/, or a missing file: MkDocs reports it
        rel = target.relative_to(ROOT).as_posix()
        if m["bang"] and target.is_file():
            here = posixpath.dirname(page.file.src_uri)
            return f"![{m['text']}]({posixpath.relpath(_PREFIX + rel, here or '.')})"
        text = m["text"].strip("`")
        return f"`{rel}`" if text in (rel, posixpath.basename(rel)) else f"{m['text']} (`{rel}` in the repository)"

    return _LINK.sub(replace, markdown)
