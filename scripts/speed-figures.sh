#!/usr/bin/env bash
# Reruns the speed benchmarks behind the README's figures for segmentation, the renderer and the
# atlas (issue 14's figures), one after another in one run, and keeps what each prints in
# build/speed-figures/NAME.txt, beside the machine it ran on (CPU model, cores, memory, load
# before and after, the commit). The benchmarks run the peers side by side and print the ratios;
# the README quotes one such run. Nothing else should run on the machine meanwhile.
# Usage: bash scripts/speed-figures.sh [NAME ...]   (default: all of them; NAME as in bench_NAME)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh >&2
out="$PWD/build/speed-figures"
mkdir -p "$out"
names=("$@")
if [ ${#names[@]} -eq 0 ]; then
    names=(classify morphology components segment_peers recipe slice_interpolation
           render render_peer render_mesh_peer entry_blob atlas_ls)
fi
{
    echo "date: $(date -u '+%Y-%m-%d %H:%M UTC')"
    echo "commit: $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
    echo "cpu: $(lscpu | sed -n 's/^Model name: *//p' | head -1), $(nproc) cores"
    echo "memory: $(free -g | awk '/^Mem:/ {print $2}') GiB"
    echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
} >"$out/machine.txt"
cat "$out/machine.txt"
for name in "${names[@]}"; do
    bin="build/bin/bench_$name"
    if [ ! -x "$bin" ]; then
        echo "speed-figures: bench_$name was not built (its peer is missing); skipped" | tee "$out/$name.txt"
        continue
    fi
    echo "== bench_$name"
    start=$(date +%s)
    (cd build && "../$bin") 2>&1 | tee "$out/$name.txt"
    echo "(bench_$name took $(($(date +%s) - start)) s)"
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)" | tee -a "$out/machine.txt"
echo "speed-figures: wrote $out" >&2
