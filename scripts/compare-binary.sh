# Sourced by the scripts that run long sweeps: `compare_binary` prints the path of the compare
# binary they should run. It is $BIN if set (an already built one); otherwise a release build
# copied aside, so that a rebuild while the runs go on never replaces the binary they execute.
compare_binary() {
  if [ -n "${BIN:-}" ]; then
    echo "$BIN"
    return
  fi
  cargo build --release -p compare >&2
  local dir
  dir="$(mktemp -d)"
  cp target/release/compare "$dir/compare"
  echo "$dir/compare"
}
