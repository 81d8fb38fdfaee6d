#!/usr/bin/env bash
# Every test of the project, on a fresh machine (this is what CI runs through .ci/run):
#   1. what the tests need and a new machine may lack: the DejaVu font for plot labels (apt), and a
#      Python venv with the pinned fmpy and its checks (tests/python/requirements.txt);
#   2. formatting, clippy with warnings as errors, rustdoc with warnings as errors;
#   3. the FMUs packaged (cargo run --release -p fmu-build) and the CLI built;
#   4. the Rust tests, optimised (heavy closed-loop tests need it), then the fmpy tests.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

step "system packages"
# fonts-dejavu-core: plot labels; libopenblas-dev + libgfortran-12-dev: the SDP solver of the offline
# synthesis crate (never linked by a shipped FMU, docs/interfaces.md 1); libtbb12: Ecos (ecospy),
# one of the independent importers of the SSP tests.
missing=()
for pkg in fonts-dejavu-core libopenblas-dev libgfortran-12-dev libtbb12; do
  dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo_cmd=""; [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq && $sudo_cmd apt-get install -y -qq "${missing[@]}"
fi

step "python venv with pinned fmpy, libcosimpy and ecospy"
if [ ! -x .venv/bin/python ] || ! .venv/bin/python -c 'import fmpy, scipy, pytest, libcosimpy, ecospy' 2>/dev/null; then
  python3 -m venv .venv
  .venv/bin/pip install -q --disable-pip-version-check -r tests/python/requirements.txt
fi
# dask.distributed for the campaign driver (scripts/campaign_dask.py): an older venv gets it too.
if ! .venv/bin/python -c 'import dask.distributed' 2>/dev/null; then
  .venv/bin/pip install -q --disable-pip-version-check -r tests/python/requirements.txt
fi

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy (warnings are errors)"
cargo clippy --workspace --all-targets --release -- -D warnings

step "cargo doc (warnings are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --release -q

step "package the FMUs and build the CLI"
cargo run --release -q -p fmu-build
cargo build --release -q --bin hssv

step "Rust tests (optimised)"
cargo test --workspace --release

step "fmpy, libcosim and Ecos tests"
.venv/bin/python -m pytest -q tests/python

step "all tests passed"
