#!/usr/bin/env bash
# The GPU checks and figures on a machine with a real GPU, in one go: a release build, the GPU
# tests with a GPU required, then the contacts, bonds and batch benchmarks on the GPU and the
# full-scale mpt-scale beds on the CPU and the GPU. Everything lands in $OUT (default
# ./gpu-bench-out): one log per stage and the JSON lines of the benchmarks. About 8 minutes on one
# H100 with 16 cores, most of it the build.
#
# A stage that fails is logged and the next one still runs; the exit status says whether all
# passed. WGPU_BACKEND is passed through (unset: every backend wgpu knows is tried).
set -uo pipefail
cd "$(dirname "$0")/.."

out="${OUT:-gpu-bench-out}"
mkdir -p "$out"
export DEMBPM_REQUIRE_GPU=1
export CARGO_TERM_COLOR=never
# The Vulkan loader wants a runtime folder; without one it prints a warning per adapter probe.
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/xdg-runtime-$UID}"
mkdir -p -m 700 "$XDG_RUNTIME_DIR"

failed=0
# stage NAME LIMIT_S COMMAND...: runs COMMAND with a time limit, output to $out/NAME.log.
stage() {
    local name=$1 limit=$2
    shift 2
    local t0=$SECONDS
    echo "== $name: $*" | tee -a "$out/summary.txt"
    if timeout "$limit" "$@" >"$out/$name.log" 2>&1; then
        echo "   ok in $((SECONDS - t0)) s" | tee -a "$out/summary.txt"
    else
        echo "   FAILED (status $?) after $((SECONDS - t0)) s; tail of $name.log:" | tee -a "$out/summary.txt"
        tail -n 20 "$out/$name.log" | tee -a "$out/summary.txt"
        failed=1
    fi
}

{
    date -u
    nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv 2>/dev/null || echo "no nvidia-smi"
    nproc
} >"$out/machine.txt" 2>&1

stage build 300 cargo build --release -p dembpm
bin=target/release/dembpm
stage info 60 "$bin" info
# The bench below must run on the hardware adapter, not on a software one that may also be there.
if grep -q "software" "$out/info.log"; then
    echo "   the best adapter is a software one: the GPU figures would not be the GPU's" | tee -a "$out/summary.txt"
    failed=1
fi
stage gpu-tests 300 cargo test --release --test gpu_validation --test backend_agreement --test 'agree_*'
stage gpu-unit-tests 180 cargo test --release -p dembpm-solver --lib gpu::
stage bench-contacts-bonds 240 "$bin" bench contacts bonds --backend gpu --json
stage bench-batch 240 "$bin" bench batch --backend gpu --json --repeats 1
stage bench-mpt-scale 300 "$bin" bench mpt-scale --json --repeats 2
for name in bench-contacts-bonds bench-batch bench-mpt-scale; do
    grep '^{' "$out/$name.log" >>"$out/bench.jsonl" || true
done
echo "== done in $SECONDS s, $(grep -c . "$out/bench.jsonl" 2>/dev/null || echo 0) figures in $out/bench.jsonl" | tee -a "$out/summary.txt"
exit "$failed"
