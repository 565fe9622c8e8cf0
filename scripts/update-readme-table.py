#!/usr/bin/env python3
"""Copies docs/results/figure2/table.md and claims.md (written by `compare report
docs/results/figure2`) into the README between the `<!-- table.md -->` and `<!-- /table.md -->`
markers and the `<!-- claims.md -->` and `<!-- /claims.md -->` markers.

    scripts/update-readme-table.py
"""
import pathlib
import re

root = pathlib.Path(__file__).resolve().parent.parent
readme = root / "README.md"
text = readme.read_text()
for name in ("table.md", "claims.md"):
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
