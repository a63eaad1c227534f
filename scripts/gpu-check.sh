#!/usr/bin/env bash
# The hardware-GPU check, made to give trustworthy numbers in one short run on an NVIDIA
# machine without Rust.
#
# Here, where Rust is:
#   scripts/gpu-check.sh --prepare
# builds the release binary and the test executable, strips both, and copies them into
# .gpu-check/ (ignored by git; carried to the GPU machine, under 64 MiB together). Then, on the
# GPU machine, from the repository root:
#   bash scripts/gpu-check.sh
# It prints the machine (nvidia-smi, the driver's libraries, /dev/nvidia*), makes the NVIDIA
# Vulkan driver findable when the container lacks its ICD manifest, and stops unless wgpu sees
# a discrete GPU (never benchmarking a software adapter by mistake). Then: the GPU tests (with
# a timeout; a failure does not stop the script), a throughput scan of basin starts from 64^2
# to 4096^2 for m = 2, 8, 32 and both fields on the GPU and the fast CPU kernel of the same
# host (the GPU in f32 and, where the adapter has it, f64), GPU-against-CPU agreement of a
# 1024^2 map's arrays with cmp in both precisions, and the paper's sweep on
# both backends. nvidia-smi is sampled in the background throughout. Everything lands in
# $OUT/gpu-check (default /tmp/gpu-check), with a summary at the end.
#
# GPU_CHECK_DRY=1 runs the same steps at tiny sizes on any adapter (e.g. llvmpipe here), to
# check the script itself.
set -uo pipefail
cd "$(dirname "$0")/.."

if [ "${1:-}" = "--prepare" ]; then
    set -e
    cargo build --release
    test_bin=$(cargo test --release --no-run --message-format=json 2>/dev/null \
        | grep -o '"executable":"[^"]*/deps/navfield-[0-9a-f]*"' | head -n 1 | cut -d'"' -f4)
    [ -n "$test_bin" ] || { echo "error: no test executable found" >&2; exit 1; }
    mkdir -p .gpu-check
    strip -o .gpu-check/navfield target/release/navfield
    strip -o .gpu-check/navfield-tests "$test_bin"
    grep -qx '/.gpu-check/' .git/info/exclude 2>/dev/null || echo '/.gpu-check/' >> .git/info/exclude
    ls -la .gpu-check
    total=$(du -cb .gpu-check/navfield .gpu-check/navfield-tests | tail -n 1 | cut -f1)
    echo "carry: $total bytes"
    if [ "$total" -ge $((64 * 1024 * 1024)) ]; then
        echo "error: .gpu-check is over 64 MiB and will not travel" >&2
        exit 1
    fi
    exit 0
fi

dry=${GPU_CHECK_DRY:-0}
out=${OUT:-/tmp}/gpu-check
mkdir -p "$out"
bin=.gpu-check/navfield
tests=.gpu-check/navfield-tests
[ -x "$bin" ] || bin=target/release/navfield
# The tests run the binary through this variable: the path cargo baked in is this machine's.
export NAVFIELD_BIN="$PWD/$bin"

echo "== machine" | tee "$out/machine.txt"
{
    date -u
    command -v nvidia-smi >/dev/null && nvidia-smi
    ls -la /dev/nvidia* 2>&1
    ldconfig -p 2>/dev/null | grep -Ei 'nvidia|libvulkan|libEGL_nvidia' || echo "no NVIDIA or Vulkan libraries in ldconfig's cache"
    ls /usr/share/vulkan/icd.d /etc/vulkan/icd.d /usr/local/nvidia/share/vulkan/icd.d 2>&1
} 2>&1 | tee -a "$out/machine.txt"

if [ -d .gl ] && ls .gl/*.deb >/dev/null 2>&1; then
    for f in .gl/*.deb; do dpkg -x "$f" /; done
    ldconfig
fi

# Headless containers often carry the NVIDIA driver's libraries but no Vulkan ICD manifest:
# write one pointing at libEGL_nvidia.so.0, the library that holds the driver's Vulkan entry.
icd=""
for f in /usr/share/vulkan/icd.d/nvidia_icd.json /etc/vulkan/icd.d/nvidia_icd.json \
    /usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json; do
    [ -f "$f" ] && icd=$f && break
done
if [ -z "$icd" ] && ldconfig -p 2>/dev/null | grep -q libEGL_nvidia.so.0; then
    icd="$out/nvidia_icd.json"
    cat > "$icd" <<'EOF'
{
    "file_format_version": "1.0.0",
    "ICD": { "library_path": "libEGL_nvidia.so.0", "api_version": "1.3" }
}
EOF
    echo "wrote $icd"
fi
if [ -n "$icd" ]; then
    export VK_ICD_FILENAMES="$icd" VK_DRIVER_FILES="$icd"
fi

echo "== adapters"
"$bin" devices 2>&1 | tee "$out/devices.txt"
if [ "$dry" != 1 ] && ! grep -q 'DiscreteGpu' "$out/devices.txt"; then
    echo "error: wgpu sees no discrete GPU; the Vulkan loader's account follows" | tee -a "$out/devices.txt"
    VK_LOADER_DEBUG=all "$bin" devices 2>&1 | tail -n 60 | tee "$out/loader.txt"
    exit 1
fi

sampler=""
if command -v nvidia-smi >/dev/null; then
    nvidia-smi --query-gpu=timestamp,name,utilization.gpu,memory.used,power.draw,clocks.sm \
        --format=csv -lms 500 > "$out/nvidia-smi.csv" 2>&1 &
    sampler=$!
fi
trap '[ -n "$sampler" ] && kill "$sampler" 2>/dev/null' EXIT

echo "== GPU tests"
if [ -x "$tests" ]; then
    NAVFIELD_REQUIRE_GPU=1 timeout "${GPU_CHECK_TEST_TIMEOUT:-300}" "$tests" gpu:: gpu_f64:: shaders:: > "$out/tests.txt" 2>&1
    echo "exit status $?" >> "$out/tests.txt"
    grep -E "^test .*(FAILED|ok)$|test result|exit status" "$out/tests.txt" | tail -n 40
else
    echo "no test executable in .gpu-check (run scripts/gpu-check.sh --prepare where Rust is)" | tee "$out/tests.txt"
fi

if [ "$dry" = 1 ]; then
    sizes=${GPU_CHECK_RES:-"16 32"} agree=48 trials=4 ms="2 8"
else
    sizes=${GPU_CHECK_RES:-"64 256 1024 4096"} agree=1024 trials=100 ms="2 8 32"
fi

echo "== throughput scan"
: > "$out/bench.txt"
for field in corrected navigation; do
    for m in $ms; do
        for res in $sizes; do
            for backend in gpu cpu; do
                # The CPU kernel only at the smaller sizes: the largest would take many minutes.
                [ "$backend" = cpu ] && [ "$res" -gt 1024 ] && continue
                # The GPU in f32 and f64 (a row each; f64 only where the adapter has it).
                precision=$([ "$backend" = gpu ] && echo "--precision f32,f64")
                timeout 300 "$bin" bench --backend "$backend" --res "$res" --field "$field" --m "$m" $precision \
                    >> "$out/bench.txt" 2>&1 || echo "bench $backend $res $field m=$m: exit $?" >> "$out/bench.txt"
            done
        done
    done
done
# Each row with its job, and each GPU row's phases (the kernel on the GPU's own clock where
# the adapter has timestamp queries).
awk '/^job:/ { job = $0 }
     /^(cpu|gpu)[ ,]|^  phases:/ { n = split(job, j, ", "); print j[1] ", " j[2] " | " $0 }' "$out/bench.txt" | tee "$out/scan.txt"

echo "== GPU (f32 and f64) against CPU, ${agree}^2 map"
for run in "gpu --precision f32" "gpu --precision f64" "cpu"; do
    name=$(echo "$run" | awk '{ print $1 ($3 == "" ? "" : "-" $3) }')
    timeout 600 "$bin" basin worlds/eight.toml --field corrected --k 15 --res "$agree" --backend $run \
        --quiet --out "$out/agree-$name.png" --npy "$out/agree-$name" > "$out/agree-$name.txt" 2>&1 \
        || echo "basin --backend $run: exit $?" >> "$out/agree-$name.txt"
done
for name in gpu-f32 gpu-f64; do
    for a in labels attractor steps final; do
        if cmp -s "$out/agree-$name.$a.npy" "$out/agree-cpu.$a.npy"; then
            echo "$name $a: identical"
        else
            echo "$name $a: differ ($(cmp -l "$out/agree-$name.$a.npy" "$out/agree-cpu.$a.npy" 2>/dev/null | wc -l) bytes)"
        fi
    done
done | tee "$out/agree.txt"

echo "== the paper's sweep on both backends ($trials trials per cell)"
for backend in gpu cpu; do
    start=$(date +%s.%N)
    timeout 600 "$bin" sweep --trials "$trials" --backend "$backend" --quiet \
        --out "$out/sweep-$backend.csv" --summary "$out/summary-$backend.csv" > "$out/sweep-$backend.txt" 2>&1
    status=$?
    echo "$backend: exit $status, $(awk "BEGIN { print $(date +%s.%N) - $start }") s"
done
if cmp -s "$out/summary-gpu.csv" "$out/summary-cpu.csv"; then
    echo "sweep summaries: identical"
else
    echo "sweep summaries differ:"
    diff "$out/summary-gpu.csv" "$out/summary-cpu.csv" | head -n 20
fi | tee "$out/sweep-agreement.txt"

echo "== summary"
head -n 3 "$out/devices.txt"
grep -E "test result|exit status" "$out/tests.txt"
cat "$out/scan.txt" "$out/agree.txt" "$out/sweep-agreement.txt"
