#!/usr/bin/env bash
# Model speed, C++ next to PyTorch, one thread each, one scene of 30 objects x 512 points
# (docs/model-speed.md). Prints the C++ figures per kernel variant (the FP32 ones and, where the
# CPU has AVX512-BF16, the BF16 object encoder "avx512-bf16"), the PyTorch figures, the ratios,
# and the object encoder's GFLOP/s next to the FP32 SGEMM peak measured by the same binary.
#
#   benchmarks/model/run_model_speed.sh [BUILD_DIR]        (default build-model)
#
# Both sides are timed by CPU time of the one working thread as well as wall time: on a shared
# machine the CPU time is the steadier figure. OMP_NUM_THREADS / OPENBLAS_NUM_THREADS are set to
# 1 for PyTorch so that neither OpenMP nor OpenBLAS adds threads; OPENBLAS_CORETYPE and
# OPENBLAS_L2_SIZE are left as the environment sets them.
set -euo pipefail

root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-build-model}
[[ $build = /* ]] || build=$root/$build
bin=$build/benchmarks/model/model_benchmark
[[ -x $bin ]] || { echo "no $bin: build the model_benchmark target first" >&2; exit 1; }
python=/usr/bin/python3

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$bin" --export-inputs="$work/inputs"
"$bin" --benchmark_filter='BM_EmbedScene/./1/|BM_ObjectEncoder|BM_GemmPeak' \
  --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
  --benchmark_format=json >"$work/cpp.json" 2>"$work/cpp.err"
OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 \
  "$python" "$root/benchmarks/model/pytorch_reference.py" --inputs "$work/inputs" --reps 30 \
  >"$work/torch.json"
# The same with glibc keeping freed memory (as training/sgalign_train/trainer.py does): by default
# every 15 MB activation is a fresh mmap and is page-faulted in again on each call.
MALLOC_MMAP_MAX_=0 MALLOC_TRIM_THRESHOLD_=1073741824 \
OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 \
  "$python" "$root/benchmarks/model/pytorch_reference.py" --inputs "$work/inputs" --reps 30 \
  >"$work/torch-retained.json"

"$python" - "$work/cpp.json" "$work/torch.json" "$work/torch-retained.json" <<'PY'
import json, sys

cpp = json.load(open(sys.argv[1]))
torch = json.load(open(sys.argv[2]))
retained = json.load(open(sys.argv[3]))
median = {b["run_name"]: b for b in cpp["benchmarks"] if b.get("aggregate_name") == "median"}

def find(prefix, isa):
    for name, b in median.items():
        if name.startswith(prefix) and b.get("label") == isa and not b.get("error_occurred"):
            return b
    return None

print(f"machine: {cpp['context'].get('host_name')}, {cpp['context']['num_cpus']} CPUs, "
      f"load average {['%.2f' % x for x in cpp['context'].get('load_avg', [])]}")
print(f"PyTorch {torch['torch']}, {torch['threads']} thread, OPENBLAS_CORETYPE="
      f"{torch['OPENBLAS_CORETYPE']}, OPENBLAS_L2_SIZE={torch['OPENBLAS_L2_SIZE']}")
worst = max(torch["parity_max_abs_diff"].values())
print(f"parity C++ vs PyTorch on this scene: max |difference| = {worst:.2g}")
print()
print(f"{'C++ kernels':12} {'embed ms (cpu/wall)':>22} {'encoder GFLOP/s':>16} "
      f"{'SGEMM peak GFLOP/s':>19} {'of peak':>8}")
best = None
for isa in ("baseline", "avx2", "avx512"):
    e, o, g = find("BM_EmbedScene", isa), find("BM_ObjectEncoder", isa), find("BM_GemmPeak", isa)
    if e is None:
        print(f"{isa:12} (not supported by this CPU)")
        continue
    share = o["GFLOPs"] / g["GFLOPs"]
    print(f"{isa:12} {e['cpu_time']:10.2f} / {e['real_time']:8.2f} {o['GFLOPs']:16.1f} "
          f"{g['GFLOPs']:19.1f} {share:8.0%}")
    if best is None or e["cpu_time"] < best[1]["cpu_time"]:
        best = (isa, e, o, g)
# The BF16 encoder's share is of the FP32 SGEMM peak (its own arithmetic has twice the peak).
bf16 = None
e, o, g = find("BM_EmbedScene", "avx512-bf16"), find("BM_ObjectEncoder", "avx512-bf16"), \
    find("BM_GemmPeak", "avx512")
if e is None or o is None:
    print(f"{'avx512-bf16':12} (not supported by this CPU)")
else:
    bf16 = (e, o)
    share = f"{o['GFLOPs'] / g['GFLOPs']:8.0%}" if g else f"{'-':>8}"
    print(f"{'avx512-bf16':12} {e['cpu_time']:10.2f} / {e['real_time']:8.2f} {o['GFLOPs']:16.1f} "
          f"{(g['GFLOPs'] if g else float('nan')):19.1f} {share} (of the FP32 peak)")

print()
for label, run in (("default malloc", torch), ("freed memory kept", retained)):
    for form in ("addmm", "conv1d"):
        t = run[f"embed_{form}_ms"]
        enc = run[f"object_encoder_{form}_gflops_cpu"]
        print(f"PyTorch ({form:6}, {label:17}) embed ms (cpu/wall) {t['cpu']:8.2f} / "
              f"{t['wall']:8.2f}, encoder {enc:.1f} GFLOP/s")
isa, e, o, g = best
peak = max(find("BM_GemmPeak", i)["GFLOPs"] for i in ("baseline", "avx2", "avx512")
           if find("BM_GemmPeak", i))
print()
print(f"best C++ variant: {isa}")
for label, run in (("default malloc", torch), ("freed memory kept", retained)):
    for form in ("addmm", "conv1d"):
        t = run[f"embed_{form}_ms"]
        print(f"ratio PyTorch({form}, {label}) / C++: cpu {t['cpu'] / e['cpu_time']:.2f}x, "
              f"wall {t['wall'] / e['real_time']:.2f}x")
print(f"object encoder: {o['GFLOPs']:.1f} GFLOP/s = {o['GFLOPs'] / peak:.0%} of the measured "
      f"SGEMM peak {peak:.1f} GFLOP/s")
if bf16 is not None:
    be, bo = bf16
    fe, fo = find("BM_EmbedScene", "avx512"), find("BM_ObjectEncoder", "avx512")
    print()
    print("C++ BF16 object encoder (avx512-bf16):")
    if fe and fo:
        print(f"ratio C++ FP32 avx512 / C++ BF16: embed cpu {fe['cpu_time'] / be['cpu_time']:.2f}x, "
              f"wall {fe['real_time'] / be['real_time']:.2f}x; object encoder cpu "
              f"{fo['cpu_time'] / bo['cpu_time']:.2f}x")
    for label, run in (("default malloc", torch), ("freed memory kept", retained)):
        for form in ("addmm", "conv1d"):
            t = run[f"embed_{form}_ms"]
            tuned = "tuned " if label == "freed memory kept" else ""
            print(f"ratio {tuned}PyTorch({form}, {label}) / C++ BF16: "
                  f"cpu {t['cpu'] / be['cpu_time']:.2f}x, wall {t['wall'] / be['real_time']:.2f}x")
PY
