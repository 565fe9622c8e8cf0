#!/usr/bin/env python3
"""Copies docs/results/figure2/table.md (written by `compare report docs/results/figure2`) into
the README between the `<!-- table.md -->` and `<!-- /table.md -->` markers.

    scripts/update-readme-table.py
"""
import pathlib
import re

root = pathlib.Path(__file__).resolve().parent.parent
readme = root / "README.md"
table = (root / "docs/results/figure2/table.md").read_text().strip()
text = readme.read_text()
new, n = re.subn(
    r"<!-- table.md -->.*?<!-- /table.md -->",
    lambda _: f"<!-- table.md -->\n{table}\n<!-- /table.md -->",
    text,
    flags=re.S,
)
if n != 1:
    raise SystemExit("README.md: expected one <!-- table.md --> ... <!-- /table.md --> block")
readme.write_text(new)
