"""The README and the manual in docs/ render, link and run as printed.

Every Markdown file (README.md, docs/*.md) is parsed by markdown-it-py, a
CommonMark parser, and must have:

- no unclosed code fence: a fence that runs to the end of the document, or
  a fence line that carries prose (```` ``` The next… ````, which CommonMark
  reads as text inside the block, so that everything down to the next fence
  renders as code), or a fence opened in the middle of a paragraph;
- no broken relative link or image: the file (or folder) must exist, and a
  `#anchor` must be the slug of a heading of the target, by GitHub's rule
  (lower case, punctuation dropped except `-` and `_`, spaces to `-`, a
  repeated heading gets `-1`, `-2`, …).

**Runnable examples.** A fenced block with info string `sh` right after the
HTML comment `<!-- test: run -->` is run by `bash -e` in a fresh temporary
folder, one folder per document and its blocks in order (a block may read
what an earlier one wrote), where `robots/` and `docs/` are the repository's (symbolic links) and
`pkm` is the CLI of this checkout; it must exit 0. Lines ending in `\\` go
on; `#` starts a comment. Keep such examples fast (tiny grids, few poses):
this whole file runs in well under a minute. Blocks without the marker are
shown, never run (they may take minutes or need a cluster).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import unicodedata
from pathlib import Path

import pytest
from markdown_it import MarkdownIt

from helpers import FOUR_BAR_READINGS

ROOT = Path(__file__).resolve().parent.parent
DOCS = sorted([ROOT / "README.md", *(ROOT / "docs").glob("*.md")])
RUN_MARKER = "<!-- test: run -->"

_md = MarkdownIt("commonmark").enable("table")


def _name(path: Path) -> str:
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else path.name


def _tokens(path: Path):
    return _md.parse(path.read_text(encoding="utf-8"))


def _plain(inline) -> str:
    """The text of a heading as GitHub sees it: code spans keep their text."""
    return "".join(c.content for c in (inline.children or []) if c.type in ("text", "code_inline"))


def github_slug(text: str) -> str:
    """GitHub's heading anchor: lower case, keep letters, digits, `-`, `_` and spaces, spaces to `-`."""
    kept = "".join(ch for ch in text.lower() if ch in "-_ " or unicodedata.category(ch)[0] in "LN")
    return kept.replace(" ", "-")


def anchors(path: Path) -> set[str]:
    tokens = _tokens(path)
    seen: dict[str, int] = {}
    out = set()
    for i, tok in enumerate(tokens):
        if tok.type == "heading_open":
            slug = github_slug(_plain(tokens[i + 1]))
            n = seen.get(slug, 0)
            seen[slug] = n + 1
            out.add(slug if n == 0 else f"{slug}-{n}")
    return out


def fence_problems(path: Path) -> list[str]:
    text = path.read_text(encoding="utf-8")
    lines = text.split("\n")
    problems = []
    for tok in _tokens(path):
        if tok.type == "fence":
            start, end = tok.map
            where = f"{_name(path)}:{start + 1}"
            closer = lines[end - 1].strip() if end - 1 > start else ""
            char = tok.markup[0]
            if not (closer and set(closer) == {char} and len(closer) >= len(tok.markup)):
                problems.append(f"{where}: the fence opened here is never closed (it runs to the end)")
            for k, line in enumerate(tok.content.split("\n")):
                stripped = line.strip()
                if stripped.startswith(tok.markup) and stripped.strip(char):
                    problems.append(
                        f"{_name(path)}:{start + 2 + k}: a fence line with prose on it ({stripped[:40]!r}): "
                        "CommonMark does not close a fence there"
                    )
        elif tok.type == "inline" and "```" in tok.content:
            problems.append(f"{_name(path)}:{tok.map[0] + 1}: a code fence inside a paragraph")
    return problems


def _links(path: Path):
    for tok in _tokens(path):
        if tok.type != "inline":
            continue
        for child in tok.children or []:
            target = child.attrs.get("href") if child.type == "link_open" else None
            if child.type == "image":
                target = child.attrs.get("src")
            if isinstance(target, str):
                yield tok.map[0] + 1, target


def link_problems(path: Path) -> list[str]:
    problems = []
    for line, target in _links(path):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I):
            continue  # https:, mailto: …: not ours to check
        file_part, _, anchor = target.partition("#")
        dest = (path.parent / file_part).resolve() if file_part else path
        where = f"{_name(path)}:{line}: link {target!r}"
        if not dest.exists():
            problems.append(f"{where}: no such file")
            continue
        if anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            problems.append(f"{where}: {_name(dest)} has no heading with the anchor #{anchor}")
    return problems


def runnable_blocks(path: Path) -> list[tuple[int, str]]:
    tokens = _tokens(path)
    blocks = []
    for i, tok in enumerate(tokens):
        if tok.type == "fence" and i > 0:
            before = tokens[i - 1]
            if before.type == "html_block" and before.content.strip() == RUN_MARKER:
                assert tok.info.strip() == "sh", f"{_name(path)}:{tok.map[0] + 1}: a runnable block must be `sh`"
                blocks.append((tok.map[0] + 1, tok.content))
    return blocks


@pytest.mark.parametrize("path", DOCS, ids=_name)
def test_renders_without_unclosed_fences(path):
    assert fence_problems(path) == []


@pytest.mark.parametrize("path", DOCS, ids=_name)
def test_relative_links_resolve(path):
    assert link_problems(path) == []


def test_checks_catch_what_they_are_for(tmp_path):
    """The checks above find a fence closed on a prose line, a fence never closed and broken links."""
    (tmp_path / "other.md").write_text("# Other page\n\n## A `code` heading, too\n")
    bad = tmp_path / "bad.md"
    bad.write_text(
        "# Title\n\n```sh\npkm info robots/delta.yaml\n``` The second installs…\n\ntext\n\n"
        "[a](missing.md) [b](other.md#nope) [c](other.md#a-code-heading-too) [d](#title)\n"
    )
    problems = fence_problems(bad)
    assert any("prose" in p for p in problems) and any("never closed" in p for p in problems)
    bad.write_text("# Title\n\n[a](missing.md) [b](other.md#nope) [c](other.md#a-code-heading-too) [d](#title)\n")
    assert [p.split(": ", 2)[1] for p in link_problems(bad)] == ["link 'missing.md'", "link 'other.md#nope'"]


def test_github_slugs():
    # GitHub's anchors of these headings, as its renderer makes them
    assert github_slug("One pose: `pkm solve`") == "one-pose-pkm-solve"
    assert github_slug("Input files (CSV)") == "input-files-csv"
    assert github_slug("`extends: other.yaml`") == "extends-otheryaml"


def _pkm_on_path(tmp_path: Path) -> dict[str, str]:
    bin_dir = tmp_path / ".bin"
    bin_dir.mkdir()
    pkm = bin_dir / "pkm"
    pkm.write_text(f'#!/bin/sh\nexec "{sys.executable}" -m pkmcli "$@"\n')
    pkm.chmod(0o755)
    env = dict(os.environ)
    env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env["MPLBACKEND"] = "Agg"
    return env


RUNNABLE = [path for path in DOCS if runnable_blocks(path)]


def test_the_fit_example_reads_the_tests_readings():
    """docs/examples/four-bar-readings.csv is the readings the fit tests use (tests/helpers.py)."""
    assert (ROOT / "docs" / "examples" / "four-bar-readings.csv").read_text(encoding="utf-8") == FOUR_BAR_READINGS


def test_there_are_runnable_examples():
    assert {"README.md", "docs/tutorial.md", "docs/analyses.md"} <= {_name(p) for p in RUNNABLE}


@pytest.mark.parametrize("path", RUNNABLE, ids=_name)
def test_runnable_examples_exit_0(path, tmp_path):
    """A document's runnable blocks, in order, in one folder: a block may read what an earlier one wrote."""
    for name in ("robots", "docs"):
        (tmp_path / name).symlink_to(ROOT / name)
    env = _pkm_on_path(tmp_path)
    for line, code in runnable_blocks(path):
        result = subprocess.run(
            ["bash", "-e", "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120
        )
        assert result.returncode == 0, (
            f"{_name(path)}:{line}: exit {result.returncode}\n{code}\nstdout:\n{result.stdout[-2000:]}\n"
            f"stderr:\n{result.stderr[-2000:]}"
        )
