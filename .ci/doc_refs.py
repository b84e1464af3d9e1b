#!/usr/bin/env python3
"""Fails when a doc comment, README or doc page cites something a user cannot follow.

A reference must resolve inside the repository or be a public source. Checked in every
tracked .rs, .md and .toml file:
  * names of the project's private notes (files outside the repository);
  * paths written in backticks or as Markdown links that look like repository files
    (`docs/x.md`, `testdata/...`, `beobot-map/src/grid.rs`, ...) must exist;
  * in Rust doc comments, private section codes such as "A17" or "(N2)".
Prints each offence as FILE:LINE: reason, and exits 1 if there is any.
"""
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PRIVATE = re.compile(r"algorithms\.md|hw-protocols\.md|layout\.md|style\.md|\.\./shared|/work/")
# Section codes of the private notes: a capital A, V, N, L, H or S and one or two digits,
# as a word. L1/L2 norms, matrix entries (M13) and the like are not of this form or are
# allowed below.
CODE = re.compile(r"\b([AVNLHS])(\d{1,2})\b")
NORM_WORDS = re.compile(r"norm|distance|\|dx\||penalt|regulari|L1\b.*L2\b|L2\b.*L1\b", re.I)
PATHLIKE = re.compile(
    r"(?:`|\]\()((?:\.\./)*(?:docs|testdata|examples|benches|beobot-[a-z]+|\.ci)/[A-Za-z0-9_./-]+)"
)


def tracked():
    out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True)
    return [f for f in out.stdout.split("\n") if f.endswith((".rs", ".md", ".toml"))]


def main():
    bad = []
    for rel in tracked():
        if rel.startswith(".ci/") or "/fuzz/corpus/" in rel:
            continue
        path = os.path.join(ROOT, rel)
        try:
            lines = open(path, encoding="utf-8").read().split("\n")
        except (OSError, UnicodeDecodeError):
            continue
        for n, line in enumerate(lines, 1):
            if PRIVATE.search(line):
                bad.append(f"{rel}:{n}: cites a file outside the repository: {line.strip()}")
            is_doc = rel.endswith(".md") or line.lstrip().startswith(("///", "//!"))
            if not is_doc:
                continue
            # SOURCES.md files name paths inside the upstream repositories they cite.
            for m in ([] if rel.endswith("SOURCES.md") else PATHLIKE.finditer(line)):
                target = m.group(1).rstrip(".,)")
                base = ROOT if not target.startswith("../") else os.path.dirname(path)
                if not os.path.exists(os.path.normpath(os.path.join(base, target))):
                    # Paths relative to the file itself (crate READMEs) count too.
                    if not os.path.exists(os.path.normpath(os.path.join(os.path.dirname(path), target))):
                        bad.append(f"{rel}:{n}: no such file in the repository: {target}")
            if rel.endswith(".rs"):
                # Code spans hold byte values and identifiers (`0xCA 12 A5`), not citations.
                for m in CODE.finditer(re.sub(r"`[^`]*`", "", line)):
                    if m.group(1) == "L" and m.group(2) in ("1", "2") and NORM_WORDS.search(line):
                        continue
                    bad.append(f"{rel}:{n}: private section code {m.group(0)}: {line.strip()}")
    for b in bad:
        print(b)
    if bad:
        print(f"{len(bad)} dangling references", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
