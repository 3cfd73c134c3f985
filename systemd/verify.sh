#!/usr/bin/env bash
# Checks the unit files with `systemd-analyze verify`. The units name the installed binaries in
# /usr/local/bin, which a build machine does not have, so the check runs on copies that point at
# stand-in executables in a temporary directory; everything else is verified as written.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(mktemp -d)"
trap 'rm -rf "$root"' EXIT
mkdir -p "$root/bin"
for exe in scomberd scomber-ahrs scomber-gnss scomber-plant scomber-gateway; do
    printf '#!/bin/sh\nexit 0\n' >"$root/bin/$exe"
    chmod +x "$root/bin/$exe"
done
units=()
for unit in "$here"/*.service; do
    name="$(basename "$unit")"
    sed "s|/usr/local/bin/|$root/bin/|g" "$unit" >"$root/$name"
    units+=("$root/$name")
done
# verify prints problems on stderr and exits non-zero on errors; warnings are made fatal too.
out="$(systemd-analyze verify --man=no "${units[@]}" 2>&1)" || { echo "$out"; exit 1; }
if [ -n "$out" ]; then echo "$out"; exit 1; fi
echo "systemd units verified: ${units[*]##*/}"
