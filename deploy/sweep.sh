#!/bin/sh
# The two commands every job template of deploy/ runs (docs/scale.md); tests/all/cli_shards.rs runs this
# very script, so the templates cannot drift from the CLI.
#
#   deploy/sweep.sh shard SCENARIO K N OUTROOT   run shard K of N into OUTROOT/shard-K-of-N (resumes)
#   deploy/sweep.sh merge SCENARIO N OUTROOT OUT merge OUTROOT/shard-*-of-N into OUT
#
# DPBENCH names the dpbench binary (default: dpbench on PATH); THREADS the worker threads (0: all cores).
set -eu
DPBENCH="${DPBENCH:-dpbench}"
THREADS="${THREADS:-0}"
what="$1"
case "$what" in
shard)
    scenario="$2"; k="$3"; n="$4"; root="$5"
    # --resume: a requeued or restarted job continues from its journal (a finished shard is left as is)
    exec "$DPBENCH" run "$scenario" --shard "$k/$n" --out "$root/shard-$k-of-$n" --threads "$THREADS" --resume
    ;;
merge)
    scenario="$2"; n="$3"; root="$4"; out="$5"
    shards=""
    i=1
    while [ "$i" -le "$n" ]; do
        shards="$shards $root/shard-$i-of-$n"
        i=$((i + 1))
    done
    # shellcheck disable=SC2086 # the shard folders are separate words
    exec "$DPBENCH" merge $shards --scenario "$scenario" --out "$out"
    ;;
*)
    echo "usage: $0 shard SCENARIO K N OUTROOT | merge SCENARIO N OUTROOT OUT" >&2
    exit 2
    ;;
esac
