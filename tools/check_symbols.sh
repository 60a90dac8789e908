#!/usr/bin/env bash
# Usage: check_symbols.sh LIB... -- SYM...
# Fails when any object in the given archives references (or defines) one of
# the given symbols: the firmware must not use the heap or stdio.
set -euo pipefail
libs=()
while (($#)) && [[ $1 != "--" ]]; do libs+=("$1"); shift; done
shift || true
syms=("$@")
nm_for() { case "$1" in *arm*) echo arm-none-eabi-nm ;; *) echo nm ;; esac; }
bad=0
for lib in "${libs[@]}"; do
    nm_tool=$(nm_for "$lib")
    listing=$("$nm_tool" -A "$lib" 2>/dev/null)
    for s in "${syms[@]}"; do
        if grep -Eq "[[:space:]][UTtWw][[:space:]]+${s}\$" <<<"$listing"; then
            echo "check_symbols: $lib uses forbidden symbol '$s':"
            grep -E "[[:space:]][UTtWw][[:space:]]+${s}\$" <<<"$listing" | sed 's/^/  /'
            bad=1
        fi
    done
done
if ((bad)); then exit 1; fi
echo "check_symbols: ${#libs[@]} archive(s) free of: ${syms[*]}"
