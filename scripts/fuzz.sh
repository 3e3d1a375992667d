#!/usr/bin/env bash
# Runs every libFuzzer target of tests/fuzz (built in BUILD_DIR by `make fuzz`) for SECONDS
# each, JOBS at a time, starting from its seed corpus. Fails when any target finds a crash, a
# leak, an input taking over 5 s, or an allocation over 2 GB; the input that did it is kept as
# BUILD_DIR/fuzz/crashes/NAME-* (add it to tests/fuzz/corpus/NAME once the bug is fixed).
# Prints one line per target and writes BUILD_DIR/fuzz/summary.tsv:
#   target  seconds  runs  execs_per_s  cov  ft  corpus_units  result
# cov = code edges covered (libFuzzer's "cov:"), ft = features; docs/reliability.md shows them.
#   usage: scripts/fuzz.sh BUILD_DIR SECONDS [JOBS] [TARGET...]
set -uo pipefail
build=${1:?usage: scripts/fuzz.sh BUILD_DIR SECONDS [JOBS] [TARGET...]}
secs=${2:?seconds per target}
jobs=${3:-$(nproc)}
shift 3 2>/dev/null || shift $#
src=$(cd "$(dirname "$0")/.." && pwd)
out="$build/fuzz"
mkdir -p "$out/crashes" "$out/logs" "$out/corpus"
targets=("$@")
[ ${#targets[@]} -eq 0 ] && mapfile -t targets < "$build/fuzz_targets.txt"
export ASAN_OPTIONS="detect_leaks=1:${ASAN_OPTIONS:-}"
# The suppressions of the sanitizer build plus the fuzz targets' own (third-party leaks on
# malformed input). Fast unwinding: slow unwinding on every malloc costs a factor of ten.
cat "$src/tests/sanitizer/lsan.supp" "$src/tests/fuzz/lsan.supp" > "$out/lsan.supp"
export LSAN_OPTIONS="suppressions=$out/lsan.supp:${LSAN_OPTIONS:-}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export OMP_NUM_THREADS=1 OMP_WAIT_POLICY=passive

run_one() {
    local t=$1 bin="$build/tests/fuzz/fuzz_$1" seeds="$src/tests/fuzz/corpus/$1" dict="$src/tests/fuzz/dict/$1.dict"
    local work="$out/corpus/$t" log="$out/logs/$t.log"
    mkdir -p "$work" "$seeds"
    local args=(-max_total_time="$secs" -timeout=5 -rss_limit_mb=2048 -malloc_limit_mb=2048 -print_final_stats=1
                -artifact_prefix="$out/crashes/$t-" -close_fd_mask=3)
    [ -f "$dict" ] && args+=(-dict="$dict")
    # OpenImageIO and libpng have no frame pointers: the PNG reader's known leak (lsan.supp)
    # matches only with full unwinding, ten times slower, so only these targets pay for it.
    # OpenImageIO also reads in 64 MB chunks: a higher bound on C++ blocks (alloc_limit_bridge.cpp).
    local lsan=$LSAN_OPTIONS newmb=24
    case $t in png|tiff) lsan="$lsan:fast_unwind_on_malloc=0" newmb=128 ;; esac
    # New units go into the work folder (first corpus argument); the seeds in the tree stay as they are.
    LSAN_OPTIONS=$lsan VP_FUZZ_NEW_LIMIT_MB=$newmb "$bin" "${args[@]}" "$work" "$seeds" > "$log" 2>&1
    local rc=$?
    local last runs eps cov ft units
    last=$(grep -E '^#[0-9]+' "$log" | tail -1)
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    eps=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
    cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<< "$last")
    ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<< "$last")
    units=$(find "$work" -type f | wc -l)
    local result=ok
    if [ $rc -ne 0 ]; then
        result=$(grep -m1 -oE 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer|UndefinedBehaviorSanitizer): [a-z-]+|runtime error|out-of-memory|timeout' "$log" | head -1)
        result=${result:-"exit $rc"}
        result="FAIL (${result// /_})"
    fi
    printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$t" "$secs" "${runs:-0}" "${eps:-0}" "${cov:-0}" "${ft:-0}" "$units" "$result"
}
export -f run_one
export build src out secs

printf 'target\tseconds\truns\texecs_per_s\tcov\tft\tcorpus_units\tresult\n' > "$out/summary.tsv"
printf '%s\n' "${targets[@]}" | xargs -P "$jobs" -I{} bash -c 'run_one {}' | sort | tee -a "$out/summary.tsv"
fails=$(grep -c 'FAIL' "$out/summary.tsv" || true)
if [ "$fails" -ne 0 ]; then
    echo "fuzz: $fails target(s) failed; logs in $out/logs, inputs in $out/crashes" >&2
    exit 1
fi
echo "fuzz: ${#targets[@]} targets, ${secs} s each, no crash, leak, hang or huge allocation ($out/summary.tsv)"
