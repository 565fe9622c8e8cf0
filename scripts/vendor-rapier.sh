#!/usr/bin/env bash
# Re-derives vendor/rapier3d from the published rapier3d 0.36.1 and the committed change
# (vendor/rapier3d/patch.diff), and checks that the result is the vendored tree, file for file.
# The published package comes through cargo (a throwaway crate that depends on it, then
# `cargo fetch`), so it is the one crates.io serves under that version. The vendored copy drops
# the package's examples, tests and packaging files (the Cargo.toml entries for them go with
# the patch) and adds the Apache-2.0 licence text and PATCHED.md.
#
#   scripts/vendor-rapier.sh           # exit 0 if vendor/rapier3d is the package plus the patch
set -euo pipefail
cd "$(dirname "$0")/.."
root="$PWD"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/fetch/src"
cat > "$work/fetch/Cargo.toml" <<'TOML'
[package]
name = "fetch-rapier3d"
version = "0.0.0"
edition = "2021"
publish = false

[dependencies]
rapier3d = "=0.36.1"
TOML
echo 'fn main() {}' > "$work/fetch/src/main.rs"
(cd "$work/fetch" && cargo fetch -q)
published="$(ls -d "${CARGO_HOME:-$HOME/.cargo}"/registry/src/*/rapier3d-0.36.1 | head -n 1)"
[ -d "$published" ] || { echo "rapier3d 0.36.1 not found in cargo's registry after fetch" >&2; exit 1; }
tree="$work/rapier3d"
cp -r "$published" "$tree"
rm -rf "$tree"/{examples,tests,Cargo.lock,Cargo.toml.orig,.cargo-ok,.cargo_vcs_info.json}
cp LICENSE-APACHE "$tree/LICENSE"
cp vendor/rapier3d/PATCHED.md vendor/rapier3d/patch.diff "$tree/"
(cd "$tree" && patch -s -p1 < "$root/vendor/rapier3d/patch.diff")
if diff -r "$tree" vendor/rapier3d; then
  echo "vendor/rapier3d is rapier3d 0.36.1 plus vendor/rapier3d/patch.diff"
else
  echo "vendor/rapier3d differs from rapier3d 0.36.1 plus vendor/rapier3d/patch.diff (above)" >&2
  exit 1
fi
