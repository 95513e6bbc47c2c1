#!/usr/bin/env bash
# A distributable wheel of the afford package for baseline x86-64, and its smoke test.
#
#   python/portable-wheel.sh [OUT_DIR]      (default target/wheels-portable)
#
# `.cargo/config.toml` builds for the native CPU (`target-cpu=native`), which makes the wheel
# of `pip install ./python` unportable. Here RUSTFLAGS, which replaces the config's
# `build.rustflags`, sets the baseline `x86-64` instead; the AVX2/AVX-512 paths of the filters
# and kernels already choose at run time (CPU checks in the learner). maturin audits the
# extension's glibc symbols and tags the wheel with the oldest manylinux policy they allow
# (it prints the tag; on Debian 12's glibc 2.36 it is manylinux_2_xx for some xx <= 36).
# The build uses its own target directory (a full release build: several minutes cold on two
# cores), so it never invalidates the native build. Then the wheel is installed into a fresh
# virtual environment and a smoke subset of the pytest suite runs against it (the full suite
# runs in .ci/run on the native build). Not part of .ci/run: it would add a second cold build
# of the whole workspace, well over CI's few-minute budget.
# Needs: cargo, python3 with venv, and the registry (maturin, gymnasium, numpy, pytest).
set -euo pipefail
cd "$(dirname "$0")/.."
out="$(realpath -m "${1:-target/wheels-portable}")"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target/portable}"
export RUSTFLAGS="-C target-cpu=x86-64"
work="$(mktemp -d)"
python3 -m venv "$work/build"
"$work/build/bin/pip" install --quiet --disable-pip-version-check maturin==1.16.0
rm -rf "$out"
"$work/build/bin/maturin" build --release --locked --manifest-path python/Cargo.toml --out "$out"
wheel="$(ls "$out"/afford-*.whl)"
echo "portable wheel: $wheel" >&2
# The smoke test: a fresh venv, the wheel alone (no source tree on the path), a subset of
# the suite that covers the env, the learner's bits and an explorer. The subset compares
# against the `afford` binary (AFFORD_BIN, default the native target/release/afford).
python3 -m venv "$work/smoke"
"$work/smoke/bin/pip" install --quiet --disable-pip-version-check \
  "$wheel" gymnasium==1.4.0 numpy==2.4.6 pytest==9.2.0
cp -r python/tests "$work/tests"
(cd "$work" && AFFORD_BIN="${AFFORD_BIN:-$OLDPWD/target/release/afford}" \
  "$work/smoke/bin/pytest" -q -p no:cacheprovider tests/test_env.py tests/test_learner.py \
  tests/test_explore.py -k "not vector")
rm -rf "$work"
echo "portable wheel passed its smoke test: $wheel" >&2
