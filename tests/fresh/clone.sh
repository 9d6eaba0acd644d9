#!/usr/bin/env bash
# Fresh machine test: clones the repository's HEAD, takes the wasm32 target
# away, and checks that `cargo xtask setup` (the set-up that `cargo xtask
# test`, `dist`, `serve` and `pkg` run first) puts it back, installs the
# browser tests' Node packages, and works on the clone it runs in.
#
#   bash tests/fresh/clone.sh          # about a minute (run by `cargo xtask test`)
#   ARAP_FRESH_FULL=1 bash tests/fresh/clone.sh   # also `cargo xtask dist` in the clone (minutes)
#
# The wasm target is removed from a private copy of the active toolchain
# (RUSTUP_HOME in a temporary directory), never from the machine's own: other
# builds on the machine keep working. RUSTUP_AUTO_INSTALL=0 keeps rustup from
# reinstalling the targets of rust-toolchain.toml by itself (it does when
# that variable is unset), so the xtask's own set-up is what is tested.
# Needs rustup and the network to its distribution server and to npm.
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
target="wasm32-unknown-unknown"

if ! command -v rustup >/dev/null; then
  echo "fresh: no rustup on this machine: skipped (the wasm32 target cannot be removed and put back)"
  exit 0
fi

tmp="$(mktemp -d "${TMPDIR:-/tmp}/arap-fresh.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT

# The toolchain the workspace uses, copied without its documentation.
# rustc names the directory it runs from (a link's target, on some machines);
# rust-toolchain.toml asks rustup for the toolchain by its own name.
sysroot="$(cd "$repo" && rustc --print sysroot)"
toolchain="$(cd "$repo" && rustup show active-toolchain | cut -d' ' -f1)"
original="${RUSTUP_HOME:-$HOME/.rustup}"
export RUSTUP_HOME="$tmp/rustup"
mkdir -p "$RUSTUP_HOME/toolchains/$toolchain"
[ -f "$original/settings.toml" ] && cp "$original/settings.toml" "$RUSTUP_HOME/"
src="$(readlink -f "$sysroot")"
for part in "$src"/*; do
  [ "$(basename "$part")" = share ] || cp -a "$part" "$RUSTUP_HOME/toolchains/$toolchain/"
done
export RUSTUP_AUTO_INSTALL=0
# What the outer cargo set for itself must not leak into the clone's builds.
unset CARGO RUSTC RUSTDOC RUSTUP_TOOLCHAIN

git clone --quiet "$repo" "$tmp/clone"
cd "$tmp/clone"
if rustup target list --installed | grep -qx "$target"; then
  rustup target remove "$target" 2>&1 | sed 's/^/fresh: /'
fi
if rustup target list --installed | grep -qx "$target"; then
  echo "fresh: could not remove $target from the copy of $toolchain" >&2
  exit 1
fi
echo "fresh: clone at $tmp/clone, $toolchain without $target"

cargo xtask setup --no-native 2>&1 | tee "$tmp/setup.log"

fail() { echo "fresh: $*" >&2; exit 1; }
grep -qF "xtask: workspace $tmp/clone" "$tmp/setup.log" || fail "the xtask did not work on the clone it ran in"
rustup target list --installed | grep -qx "$target" || fail "the set-up did not put $target back"
grep -qF "the $target target is missing: adding it" "$tmp/setup.log" || fail "the target came back, but not through the xtask"
[ -d tests/browser/node_modules/playwright-core ] || fail "the set-up did not install the browser tests' Node packages"
echo "fresh: the set-up put $target back and installed the Node packages"

if [ -n "${ARAP_FRESH_FULL:-}" ]; then
  cargo xtask dist 2>&1 | tail -n 3
  [ -f dist/index.html ] && [ -f dist/arap_wasm_bg.wasm ] || fail "cargo xtask dist made no bundle"
  echo "fresh: cargo xtask dist built the bundle in the clone"
fi
echo "fresh: ok"
