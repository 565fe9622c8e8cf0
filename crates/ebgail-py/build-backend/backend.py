"""The package's build backend: maturin's, told not to download a Rust toolchain.

Without ``cargo`` on the ``PATH``, maturin's backend would fetch a Rust toolchain of its own
(about 1 GB) into a temporary directory and build with it, silently under pip. The binding
builds the whole workspace, which needs Rust anyway, so a missing ``cargo`` should stop the
install at once with maturin's own message that Rust is needed. maturin offers no
``pyproject.toml`` setting for that, only the ``MATURIN_NO_INSTALL_RUST`` variable, set here in
the backend process that pip starts (a value the user set is kept).
"""

import os

os.environ.setdefault("MATURIN_NO_INSTALL_RUST", "1")

from maturin import (  # noqa: E402 (after the variable, which maturin reads when called)
    build_editable,
    build_sdist,
    build_wheel,
    get_requires_for_build_editable,
    get_requires_for_build_sdist,
    get_requires_for_build_wheel,
    prepare_metadata_for_build_editable,
    prepare_metadata_for_build_wheel,
)

__all__ = [
    "build_editable",
    "build_sdist",
    "build_wheel",
    "get_requires_for_build_editable",
    "get_requires_for_build_sdist",
    "get_requires_for_build_wheel",
    "prepare_metadata_for_build_editable",
    "prepare_metadata_for_build_wheel",
]
