#!/usr/bin/env python3
"""Copies generated result files into the README between their markers: Figure 2's
docs/results/figure2/aggregate.md and verdict.md (written by `compare report
docs/results/figure2`) between `<!-- aggregate.md -->` and `<!-- /aggregate.md -->` and between
`<!-- verdict.md -->` and `<!-- /verdict.md -->`, and the MuJoCo panels' combined verdict,
docs/results/mujoco/verdict.md (scripts/mujoco-report.sh), between `<!-- mujoco/verdict.md -->`
and `<!-- /mujoco/verdict.md -->`.

    scripts/update-readme-table.py
"""
import pathlib
import re

root = pathlib.Path(__file__).resolve().parent.parent
readme = root / "README.md"
text = readme.read_text()
blocks = {
    "aggregate.md": "docs/results/figure2/aggregate.md",
    "verdict.md": "docs/results/figure2/verdict.md",
    "mujoco/verdict.md": "docs/results/mujoco/verdict.md",
}
for name, source in blocks.items():
    block = (root / source).read_text().strip()
    text, n = re.subn(
        rf"<!-- {re.escape(name)} -->.*?<!-- /{re.escape(name)} -->",
        lambda _: f"<!-- {name} -->\n{block}\n<!-- /{name} -->",
        text,
        flags=re.S,
    )
    if n != 1:
        raise SystemExit(f"README.md: expected one <!-- {name} --> ... <!-- /{name} --> block")
readme.write_text(text)
