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
#
# The suite compares the package with the `afford` binary byte for byte, so the smoke test
# compares it with an `afford` built with the same flags: the physics' floats are not the same
# across CPU targets (SIMD fallbacks such as a multiply-add that is fused only where the target
# has FMA), so a portable build and a native one give different bytes for the same seed. Each
# build is deterministic on its own (same seed, same bytes, any thread count).
# Needs: cargo, python3 with venv, and the registry (maturin, gymnasium, numpy, pytest).
set -euo pipefail
cd "$(dirname "$0")/.."
out="$(realpath -m "${1:-target/wheels-portable}")"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target/portable}"
export RUSTFLAGS="-C target-cpu=x86-64"
# One GEMM kernel on every x86-64 machine: matrixmultiply picks its kernel (AVX-512, FMA+AVX2,
# AVX, or its portable fallback) from the CPU at run time unless the target fixes it at compile
# time, as the native build's does; the kernels round differently, so a portable learner would
# give other bits on another CPU. MMTEST_FEATURE (read when matrixmultiply is compiled) allows
# only the features it lists, and with "sse2" alone it is the fallback kernel everywhere.
export MMTEST_FEATURE=sse2
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
python3 -m venv "$work/build"
"$work/build/bin/pip" install --quiet --disable-pip-version-check maturin==1.16.0
rm -rf "$out"
"$work/build/bin/maturin" build --release --locked --manifest-path python/Cargo.toml --out "$out"
wheel="$(ls "$out"/afford-*.whl)"
echo "portable wheel: $wheel" >&2
cargo build --release --locked -p afford-cli
cli="$CARGO_TARGET_DIR/release/afford"
# The smoke test: a fresh venv with the wheel (the tests import the installed package: the
# source package lives in python/afford, which is not on the tests' path), and a subset of the
# suite that covers the env, the features and the learner's bits, and explorers.
python3 -m venv "$work/smoke"
"$work/smoke/bin/pip" install --quiet --disable-pip-version-check \
  "$wheel" gymnasium==1.4.0 numpy==2.4.6 pytest==9.2.0
"$work/smoke/bin/python" -c 'import afford, sys; assert "site-packages" in afford.__file__, afford.__file__'
AFFORD_BIN="$cli" "$work/smoke/bin/pytest" -q -p no:cacheprovider \
  python/tests/test_env.py python/tests/test_learner.py python/tests/test_explore.py
echo "portable wheel passed its smoke test: $wheel" >&2
