#!/usr/bin/env bash
# The speed-up of a batch spread over MPI ranks (docs/cluster.md): `dembpm bench spread`, a batch
# of COUNT small LF tests, under `mpirun -n 1` and under `mpirun -n RANKS`, alternately, ROUNDS
# times each (each run itself the median of 3 repeats), then one JSON line with the medians and
# their ratio. Needs a binary built with `--features mpi`:
#
#   cargo build --release -p dembpm --features mpi
#   scripts/cluster_bench.sh [COUNT=16] [RANKS=2] [ROUNDS=3] [BACKEND=cpu]
#
# Both configurations use every core of the node: one rank runs its scenes on all of them, R ranks
# split them (cluster/ranks.rs). Ranks are started with --bind-to none: by default Open MPI binds a
# job of one or two ranks one core each, and a lone rank would then run on one core. Extra mpirun
# options come from MPIRUN_OPTIONS, e.g. "--oversubscribe".
set -euo pipefail
cd "$(dirname "$0")/.."

count=${1:-16}
ranks=${2:-2}
rounds=${3:-3}
backend=${4:-cpu}
bin=target/release/dembpm
if ! "$bin" info | grep -q "^mpi: built in"; then
    echo "error: $bin is built without MPI; build it with: cargo build --release -p dembpm --features mpi" >&2
    exit 1
fi

# The median wall time of `dembpm bench spread` on N ranks.
wall() {
    # shellcheck disable=SC2086 # MPIRUN_OPTIONS is a list of options
    mpirun -n "$1" --bind-to none ${MPIRUN_OPTIONS:-} "$bin" bench spread --count "$count" --backend "$backend" --json \
        | sed -n 's/.*"wall_s":\([0-9.eE+-]*\),.*/\1/p'
}

one=()
many=()
for _ in $(seq "$rounds"); do
    one+=("$(wall 1)")
    many+=("$(wall "$ranks")")
done
median() { printf '%s\n' "$@" | sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
m1=$(median "${one[@]}")
mr=$(median "${many[@]}")
awk -v c="$count" -v r="$ranks" -v b="$backend" -v m1="$m1" -v mr="$mr" -v n="$rounds" -v host="$(nproc) cores" 'BEGIN {
    printf "{\"case\":\"spread-%d\",\"backend\":\"%s\",\"machine\":\"%s\",\"rounds\":%d,\"wall_s_1_rank\":%.4f,\"wall_s_%d_ranks\":%.4f,\"speedup\":%.3f}\n", c, b, host, n, m1, r, mr, m1 / mr
}'
