#!/usr/bin/env python3
"""Copies docs/results/figure2/aggregate.md and verdict.md (written by `compare report
docs/results/figure2`) into the README between the `<!-- aggregate.md -->` and
`<!-- /aggregate.md -->` markers and the `<!-- verdict.md -->` and `<!-- /verdict.md -->`
markers.

    scripts/update-readme-table.py
"""
import pathlib
import re

root = pathlib.Path(__file__).resolve().parent.parent
readme = root / "README.md"
text = readme.read_text()
for name in ("aggregate.md", "verdict.md"):
    block = (root / "docs/results/figure2" / name).read_text().strip()
    text, n = re.subn(
        rf"<!-- {re.escape(name)} -->.*?<!-- /{re.escape(name)} -->",
        lambda _: f"<!-- {name} -->\n{block}\n<!-- /{name} -->",
        text,
        flags=re.S,
    )
    if n != 1:
        raise SystemExit(f"README.md: expected one <!-- {name} --> ... <!-- /{name} --> block")
readme.write_text(text)
