#!/usr/bin/env bash
# Builds bidir's web page into web/dist/ (index.html, bidir.js, bidir_bg.wasm): a static
# folder that any file server can serve, e.g. `python3 -m http.server -d web/dist`.
# Installs what it needs from the package registries: the wasm32 target (rustup) and
# wasm-bindgen-cli at the version Cargo.lock pins (crates.io).
set -euo pipefail
cd "$(dirname "$0")/.."

rustup target list --installed | grep -qx wasm32-unknown-unknown ||
    rustup target add wasm32-unknown-unknown

version=$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/version = |"/, ""); print; exit }' Cargo.lock)
if [ "$(wasm-bindgen --version 2>/dev/null | awk '{print $2}')" != "$version" ]; then
    echo "installing wasm-bindgen-cli $version" >&2
    # Its own lock file first; a registry mirror that lacks one of the versions it pins
    # gets the newest compatible ones instead.
    cargo install wasm-bindgen-cli --version "$version" --locked ||
        cargo install wasm-bindgen-cli --version "$version"
fi

# A target folder of its own, so that this build and a native one do not wait on each other.
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-target/web}
# No debug line tables in the page: they would double the download.
export CARGO_PROFILE_RELEASE_DEBUG=false
cargo build --release --target wasm32-unknown-unknown --bin bidir
mkdir -p web/dist
wasm-bindgen --target web --no-typescript --out-dir web/dist --out-name bidir \
    "$CARGO_TARGET_DIR/wasm32-unknown-unknown/release/bidir.wasm"
cp web/index.html web/dist/index.html
echo "web/dist/ is ready: serve it, e.g. python3 -m http.server -d web/dist 8000" >&2
