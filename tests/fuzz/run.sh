#!/usr/bin/env bash
# Run the fuzz harnesses (mk/fuzz.mk): run.sh smoke|campaign SECONDS DIR NAME...
#   smoke:    each harness SECONDS on a scratch copy of tests/fuzz/seeds/NAME;
#             exit 1 on a finding (crash, sanitizer report, broken invariant).
#   campaign: each harness SECONDS on DIR/corpus/NAME (kept between runs, seeded
#             from tests/fuzz/seeds/NAME), then the line coverage of its target
#             files (FUZZ_COV_NAME) from the coverage build DIR/cov/NAME.
# Per harness one line: executions, executions per second, libFuzzer's edge
# coverage, and (campaign) line coverage.
set -uo pipefail
mode=$1; secs=$2; dir=$3; shift 3
status=0
printf '%-11s %12s %10s %8s %s\n' harness executions exec/s edges "line coverage (campaign)"
for name in "$@"; do
    seeds=tests/fuzz/seeds/$name
    findings=$dir/findings/$name
    mkdir -p "$findings"
    if [[ $mode == smoke ]]; then
        corpus=$dir/corpus-smoke/$name
        rm -rf "$corpus"
    else
        corpus=$dir/corpus/$name
    fi
    mkdir -p "$corpus"
    log=$dir/$name.$mode.log
    "$dir/$name" -max_total_time="$secs" -print_final_stats=1 -timeout=20 -rss_limit_mb=2048 -max_len=4096 \
        -artifact_prefix="$findings/" "$corpus" "$seeds" >"$log" 2>&1
    rc=$?
    execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
    rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
    edges=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*')
    lines="-"
    if [[ $mode == campaign && $rc -eq 0 ]]; then
        var=FUZZ_COV_$name
        prof=$dir/cov/$name.profraw
        rm -f "$prof"
        LLVM_PROFILE_FILE=$prof "$dir/cov/$name" -runs=0 "$corpus" "$seeds" >/dev/null 2>&1
        "$FUZZ_PROFDATA" merge -sparse "$prof" -o "$dir/cov/$name.profdata" 2>/dev/null
        # TOTAL line of llvm-cov report: ... Lines Missed Cover ... ; take the line cover column
        lines=$("$FUZZ_COV" report "$dir/cov/$name" -instr-profile="$dir/cov/$name.profdata" ${!var} 2>/dev/null |
                awk '/^TOTAL/ {print $10}')
        lines="$lines of ${!var}"
        fvar=FUZZ_FN_$name
        for fn in ${!fvar:-}; do  # functions of the app the harness reaches only in part (the loader in app_store.c)
            fl=$("$FUZZ_COV" report -show-functions "$dir/cov/$name" -instr-profile="$dir/cov/$name.profdata" \
                  firmware/app/app_*.c 2>/dev/null | awk -v f="$fn" '$1 == f || $1 ~ (":" f "$") {print $7}')
            lines="$lines; $fn ${fl:-?}"
        done
    fi
    printf '%-11s %12s %10s %8s %s\n' "$name" "${execs:-?}" "${rate:-?}" "${edges:-?}" "$lines"
    if [[ $rc -ne 0 ]]; then
        echo "fuzz: $name: finding (exit $rc), input in $findings/, log $log:" >&2
        grep -m5 -E 'invariant broken|ERROR: |runtime error|SUMMARY' "$log" >&2
        status=1
    fi
done
exit $status
