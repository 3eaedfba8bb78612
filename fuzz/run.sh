#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ with clang into their own build folder (build-fuzz:
# SGALIGN_FUZZ=ON, AddressSanitizer and UBSan; the sanitized test suites share it), makes the
# seed corpora and runs each target, either for a number of executions or for a time, then prints
# a table: target, executions, crashes, coverage, exec/s (docs/reliability.md, "Fuzzing").
#
#   fuzz/run.sh [--runs N | --seconds S] [--parallel P] [--build-dir DIR] [--no-build] [TARGET...]
#
#   --runs N       executions per target (libFuzzer -runs), e.g. 1000000
#   --seconds S    seconds per target (libFuzzer -max_total_time); default 60
#   --parallel P   targets run at once (default 1); each runs under nice -n 19
#   --build-dir D  default build-fuzz (relative to the repository root)
#   --no-build     use the targets already built in the build folder
#   TARGET...      some of the targets (default all: fuzz_npy fuzz_ply ...)
#
# Under the build folder: fuzz-seeds/<target>/ (made afresh each run), fuzz-corpus/<target>/ (the
# inputs libFuzzer kept, grown run after run), fuzz-findings/<target>/ (crash-, leak-, timeout-,
# oom- reproducers; rerun one with `<build>/fuzz/<target> <file>`), fuzz-logs/<target>.log and
# fuzz-results.md (the table). Exit status 1 when any target found something; the reproducers
# stay.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)

all_targets=(fuzz_npy fuzz_ply fuzz_scene_json fuzz_rscan_json fuzz_node_link fuzz_scene_proto
             fuzz_submit_job_json fuzz_rest_http)
runs=""
seconds=60
parallel=1
build_dir=build-fuzz
build=1
targets=()
while (($#)); do
  case "$1" in
    --runs) runs=$2; shift 2 ;;
    --seconds) seconds=$2; runs=""; shift 2 ;;
    --parallel) parallel=$2; shift 2 ;;
    --build-dir) build_dir=$2; shift 2 ;;
    --no-build) build=0; shift ;;
    -h|--help) sed -n '2,21p' "$0"; exit 0 ;;
    -*) echo "fuzz/run.sh: unknown option $1" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done
((${#targets[@]})) || targets=("${all_targets[@]}")
case "$build_dir" in /*) ;; *) build_dir="$root/$build_dir" ;; esac

if ((build)); then
  CC=clang CXX=clang++ cmake -S "$root" -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DSGALIGN_FUZZ=ON -DSGALIGN_WERROR=ON -DSGALIGN_BUILD_BENCHMARKS=OFF >/dev/null
  nice -n 19 cmake --build "$build_dir" -j "${SGALIGN_JOBS:-2}" --target sgalign_fuzzers
fi

# Seeds: what the project's writers make, and the committed fixtures.
seeds="$build_dir/fuzz-seeds"
rm -rf "$seeds"
"$build_dir/fuzz/sgalign-fuzz-seeds" "$seeds"
data="$root/tests/data"
cp "$data"/rscan/*/data.npy "$seeds/fuzz_npy/"
cp "$data"/rscan/*/*.ply "$seeds/fuzz_ply/"
cp "$data"/io/*.ply "$seeds/fuzz_ply/"
cp "$data"/io/*.json "$seeds/fuzz_scene_json/"
mkdir -p "$seeds/fuzz_node_link"
cp "$data"/io/node-link-*.json "$seeds/fuzz_node_link/"
{ cat "$data/rscan/objects.json"; printf '\0'; cat "$data/rscan/relationships.json"; } \
  >"$seeds/fuzz_rscan_json/fixture-objects-and-relationships"
cp "$data/rscan/objects.json" "$seeds/fuzz_rscan_json/fixture-objects-only"

mkdir -p "$build_dir/fuzz-logs"
# ASan: stop at the first error; LSan on (libFuzzer reports leaks as findings).
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:symbolize=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
# Temporary files of fuzz_rscan_json in memory where possible.
if [ -z "${TMPDIR:-}" ] && [ -d /dev/shm ] && [ -w /dev/shm ]; then export TMPDIR=/dev/shm; fi

run_target() {
  local t=$1
  local corpus="$build_dir/fuzz-corpus/$t" findings="$build_dir/fuzz-findings/$t"
  local log="$build_dir/fuzz-logs/$t.log"
  mkdir -p "$corpus" "$findings"
  local limit=(-max_total_time="$seconds")
  [ -n "$runs" ] && limit=(-runs="$runs")
  local dict=()
  [ -f "$root/fuzz/dicts/$t.dict" ] && dict=(-dict="$root/fuzz/dicts/$t.dict")
  local start=$SECONDS rc=0
  # -timeout: one input running this long is a finding (the REST target bounds its own waits at
  # 30 s). The first corpus folder receives the new inputs; the seeds are read only.
  nice -n 19 "$build_dir/fuzz/$t" "${limit[@]}" "${dict[@]}" -timeout=60 -rss_limit_mb=4096 \
    -print_final_stats=1 -artifact_prefix="$findings/" "$corpus" "$seeds/$t" >"$log" 2>&1 || rc=$?
  echo "$rc $((SECONDS - start))" >"$log.status"
}

# Starts every target, at most $parallel at a time.
running=0
for t in "${targets[@]}"; do
  if [ ! -x "$build_dir/fuzz/$t" ]; then
    echo "fuzz/run.sh: no target $t in $build_dir/fuzz" >&2
    exit 2
  fi
  find "$build_dir/fuzz-findings/$t" -type f -name '*-*' 2>/dev/null | sort >"$build_dir/fuzz-logs/$t.before" || true
  if [ -n "$runs" ]; then echo "fuzzing $t: $runs runs"; else echo "fuzzing $t: $seconds s"; fi
  run_target "$t" &
  running=$((running + 1))
  if ((running >= parallel)); then
    wait -n || true
    running=$((running - 1))
  fi
done
wait

results="$build_dir/fuzz-results.md"
failed=0
{
  echo "| target | executions | crashes | coverage (cov / ft) | exec/s | seconds |"
  echo "|---|---:|---:|---|---:|---:|"
  for t in "${targets[@]}"; do
    log="$build_dir/fuzz-logs/$t.log"
    read -r rc elapsed <"$log.status"
    executions=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    speed=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
    coverage=$(grep -o 'cov: [0-9]* ft: [0-9]*' "$log" | tail -1 | sed 's/cov: \([0-9]*\) ft: \([0-9]*\)/\1 \/ \2/')
    find "$build_dir/fuzz-findings/$t" -type f -name '*-*' | sort >"$log.after"
    found=$(comm -13 "$build_dir/fuzz-logs/$t.before" "$log.after" | wc -l)
    if [ "$rc" -ne 0 ] && [ "$found" -eq 0 ]; then found=1; fi  # died without a reproducer
    ((found == 0)) || failed=1
    echo "| $t | ${executions:-?} | $found | ${coverage:-?} | ${speed:-?} | $elapsed |"
  done
} >"$results"
cat "$results"
if ((failed)); then
  echo "fuzz/run.sh: findings; reproducers under $build_dir/fuzz-findings, logs under $build_dir/fuzz-logs" >&2
  for t in "${targets[@]}"; do
    comm -13 "$build_dir/fuzz-logs/$t.before" "$build_dir/fuzz-logs/$t.log.after" | sed 's/^/  /' >&2
  done
  exit 1
fi
