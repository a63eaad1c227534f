#!/usr/bin/env bash
# The hardware-GPU check: the GPU tests, `navfield devices`, and `navfield bench` on the GPU
# at 1024^2 and 4096^2 starts (and the CPU at 1024^2 for comparison), then a short table.
#
# The GPU machine has no Rust, so build here first:
#   scripts/gpu-check.sh --prepare      # release binary + test executable into .gpu-check/
# then, on the machine with the GPU, from the repository root:
#   bash scripts/gpu-check.sh
# If that machine has no Vulkan loader, carry one in .gl/ (Debian's libvulkan1 .deb files);
# this script unpacks it. GPU_CHECK_RES overrides the bench sizes (e.g. "64 128" to try it
# on a software adapter).
set -euo pipefail
cd "$(dirname "$0")/.."

if [ "${1:-}" = "--prepare" ]; then
    cargo build --release
    test_bin=$(cargo test --release --no-run 2>&1 | grep -o 'target/release/deps/navfield-[0-9a-f]*' | head -n 1)
    mkdir -p .gpu-check
    cp target/release/navfield .gpu-check/navfield
    cp "$test_bin" .gpu-check/navfield-tests
    grep -qx '/.gpu-check/' .git/info/exclude 2>/dev/null || echo '/.gpu-check/' >> .git/info/exclude
    ls -la .gpu-check
    exit 0
fi

if [ -d .gl ] && ls .gl/*.deb >/dev/null 2>&1; then
    for f in .gl/*.deb; do dpkg -x "$f" /; done
    ldconfig
fi
if [ -z "${VK_DRIVER_FILES:-}" ] && [ -f /usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json ] \
    && ! ls /usr/share/vulkan/icd.d/nvidia* >/dev/null 2>&1 && ! ls /etc/vulkan/icd.d/nvidia* >/dev/null 2>&1; then
    export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
fi

bin=.gpu-check/navfield
tests=.gpu-check/navfield-tests
[ -x "$bin" ] || bin=target/release/navfield
out=${OUT:-/tmp}/gpu-check
mkdir -p "$out"

echo "== devices"
"$bin" devices | tee "$out/devices.txt"
command -v nvidia-smi >/dev/null && nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv | tee -a "$out/devices.txt"

echo "== GPU tests"
if [ -x "$tests" ]; then
    NAVFIELD_REQUIRE_GPU=1 "$tests" gpu:: shaders:: 2>&1 | tee "$out/tests.txt" | grep -E "^test |test result"
else
    echo "no test executable in .gpu-check (run scripts/gpu-check.sh --prepare where Rust is)" | tee "$out/tests.txt"
fi

echo "== bench"
: > "$out/bench.txt"
"$bin" bench --backend all --res 1024 | tee -a "$out/bench.txt"
for res in ${GPU_CHECK_RES:-1024 4096}; do
    "$bin" bench --backend gpu --res "$res" | tee -a "$out/bench.txt"
done

echo "== summary"
printf '%-10s %-48s %12s %16s\n' res backend "wall s" "agent-steps/s"
awk '/^job:/ { split($0, a, " starts"); n = split(a[1], b, " "); res = b[n] }
     /^(cpu|gpu) / { name = $1; for (i = 2; i <= NF - 4; i++) name = name " " $i;
                     printf "%-10s %-48s %12s %16s\n", res, name, $(NF-2), $NF }' "$out/bench.txt"
