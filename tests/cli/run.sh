#!/bin/sh
# tests/cli/run.sh -- the CLI tests of build/axxb, build/axxb-sim and build/axxb-score:
# golden cases, every class of bad input (also under AddressSanitizer and
# UndefinedBehaviorSanitizer), exit codes, bit-identical estimates with bad lines mixed
# in, streaming, and every real pose stream of ../shared/data/real. Run by `make
# test-cli` from the repository root; deterministic, and a few seconds long.
#
#   BUILD=build REAL_DATA=../shared/data/real sh tests/cli/run.sh
#   REGEN=1 ...   rewrites the golden outputs (review the diff before committing it)
set -u
cd "$(dirname "$0")/../.." || exit 2

BUILD=${BUILD:-build}
REAL_DATA=${REAL_DATA:-../shared/data/real}
AXXB=$BUILD/axxb
ASAN=$BUILD/asan/axxb
SIM=$BUILD/axxb-sim
SCORE=$BUILD/axxb-score
GOLDEN=tests/cli/golden
T=$BUILD/cli-tests
rm -rf "$T" && mkdir -p "$T" || exit 2

# A sanitizer report must not pass for one of axxb's own exit codes (ASan's default
# is 1, UBSan aborts): give them codes of their own.
ASAN_OPTIONS=exitcode=99:abort_on_error=0:detect_leaks=1
UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export ASAN_OPTIONS UBSAN_OPTIONS

passed=0
failed=0
pass() { passed=$((passed + 1)); }
fail() {
    failed=$((failed + 1))
    echo "FAIL: $*"
}
# check NAME COMMAND...: the command must succeed
check() {
    name=$1
    shift
    if "$@"; then pass; else fail "$name"; fi
}

# run BIN ARGS... : stdout to $T/out, stderr to $T/err, exit code to $rc
run() {
    "$@" >"$T/out" 2>"$T/err"
    rc=$?
}

# The summary's "X" (a 4x4 list, or null) of the JSON Lines in file $1.
summary_X() {
    grep '"event":"summary"' "$1" |
        sed -n -e 's/.*"X":\(null\).*/\1/p' \
            -e 's/.*"X":\(\[\[[^]]*\],\[[^]]*\],\[[^]]*\],\[[^]]*\]\]\).*/\1/p'
}

# The summary's field $2 (a number or a string) in file $1.
summary_field() {
    grep '"event":"summary"' "$1" | sed -n "s/.*\"$2\":\"\{0,1\}\([^,}\"]*\).*/\1/p"
}

# The estimate events of file $1 without the fields that say where the sample was read.
estimates_sans_place() {
    grep '"event":"estimate"' "$1" | sed 's/"file":"[^"]*","line":[0-9]*,//'
}

# Golden files: numbers rounded to 6 significant digits (and below 1e-9 to 0), so that
# they pin the behaviour without pinning the last bits of LAPACK's arithmetic.
normalize() { awk -f tests/cli/normalize.awk "$@"; }

# golden NAME EXPECTED-FILE ACTUAL-FILE
golden() {
    if [ "${REGEN:-0}" = 1 ]; then
        cp "$3" "$2"
        pass
    elif cmp -s "$2" "$3"; then
        pass
    else
        fail "$1: differs from $2"
        diff "$2" "$3" | head -n 10
    fi
}

sanitizer_clean() { ! grep -q -e 'AddressSanitizer' -e 'runtime error' -e 'LeakSanitizer' "$1"; }

# ---- version, help, usage errors -------------------------------------------------------
version=$(sed -n 's/^#define AXXB_VERSION_STRING "\(.*\)"/\1/p' include/axxb.h)
run "$AXXB" --version
check "--version" test "$rc" = 0 -a "$(cat "$T/out")" = "axxb $version"
run "$SIM" --version
check "axxb-sim --version" test "$rc" = 0 -a "$(cat "$T/out")" = "axxb-sim $version"

run "$AXXB" --help
check "--help exit 0" test "$rc" = 0
for flag in --mount --mode --alpha-deg --beta-deg --max-translation --search-cap \
    --orthonormal-tol --min-conditioning --keyframe-deg --gate-beta-deg --gate-sigmas \
    --no-refine --unknown-scale --camera-input --layout --quat-tol --format --progress --help \
    --version; do
    check "--help lists $flag" grep -q -e "$flag" "$T/out"
done
check "--help gives units and defaults" grep -q 'degrees in \[0, 90\]$' "$T/out"
check "--help gives defaults" grep -q '\[0, 180\] (default 30)' "$T/out"
run "$SIM" --help
check "axxb-sim --help" test "$rc" = 0
for flag in --stations --substeps --seed --mount --rot-noise --trans-noise --outliers \
    --scale --camera-input --layout --digits; do
    check "axxb-sim --help lists $flag" grep -q -e "$flag" "$T/out"
done

# --help and --version are output like any other: a write that fails is said, exit 1
# (they exited 0 with nothing written). /dev/full fails every write with ENOSPC.
if [ -w /dev/full ]; then
    for cmd in "$AXXB --help" "$AXXB --version" "$SIM --help" "$SIM --version" "$SCORE --help"; do
        prog=$(basename "${cmd% *}")
        # shellcheck disable=SC2086
        $cmd >/dev/full 2>"$T/err"
        rc=$?
        check "$prog ${cmd##* } to a full disk: exit 1 and a write error" \
            sh -c "[ $rc = 1 ] && grep -q '^$prog: write error: No space left on device\$' '$T/err'"
    done
    "$SCORE" $GOLDEN/sim-eye-in-hand.txt $GOLDEN/sim-eye-in-hand.jsonl >/dev/full 2>"$T/err"
    rc=$?
    check "axxb-score's comparison (a pass) to a full disk: exit 1 and a write error" \
        sh -c "[ $rc = 1 ] && grep -q '^axxb-score: write error: No space left on device\$' '$T/err'"
fi

usage_error() { # ARGS...: axxb must exit 2, say why on stderr, print nothing on stdout
    run "$AXXB" "$@" </dev/null
    if [ "$rc" = 2 ] && [ ! -s "$T/out" ] && grep -q "^axxb: " "$T/err"; then
        pass
    else
        fail "usage error expected (exit 2) for: axxb $* (got $rc)"
    fi
}
usage_error --bogus
usage_error --mode fused-not-yet
usage_error --mode
usage_error --mount sideways
usage_error --alpha-deg 91
usage_error --alpha-deg abc
usage_error --beta-deg -1
usage_error --max-translation 0
usage_error --max-translation 1e999
usage_error --search-cap 0
# a flag the mode does not read is said so, not ignored without a word
run "$AXXB" --mode paper --gate-sigmas 5 --no-refine $GOLDEN/sim-eye-in-hand.txt
check "paper: --gate-sigmas and --no-refine have no effect, and stderr says so" \
    sh -c "grep -q '^axxb: warning: --gate-sigmas has no effect in --mode paper\$' '$T/err' &&
           grep -q '^axxb: warning: --no-refine has no effect in --mode paper\$' '$T/err'"
run "$AXXB" --alpha-deg=20 --search-cap 10 $GOLDEN/sim-eye-in-hand.txt
check "fused: --alpha-deg= and --search-cap have no effect, and stderr says so" \
    sh -c "grep -q '^axxb: warning: --alpha-deg has no effect in --mode fused\$' '$T/err' &&
           grep -q '^axxb: warning: --search-cap has no effect in --mode fused\$' '$T/err'"
run "$AXXB" --mode traditional --max-translation 5 --min-conditioning 0.01 $GOLDEN/sim-eye-in-hand.txt
check "traditional: --max-translation warned, --min-conditioning not" \
    sh -c "grep -q '^axxb: warning: --max-translation has no effect in --mode traditional\$' '$T/err' &&
           ! grep -q 'min-conditioning' '$T/err'"
run "$AXXB" --mode paper --alpha-deg 20 --max-translation 5 $GOLDEN/sim-eye-in-hand.txt
check "paper: its own flags, no warning" test -z "$(grep 'has no effect' "$T/err")"
# and a flag the layout does not read
for l in rvec matrix; do
    "$SIM" --stations 100 --layout $l >"$T/qtol-$l.txt"
    run "$AXXB" --layout $l --quat-tol 0.5 "$T/qtol-$l.txt"
    check "--layout $l: --quat-tol has no effect, and stderr says so" \
        sh -c "[ $rc = 0 ] && [ \"\$(cat '$T/err')\" = 'axxb: warning: --quat-tol has no effect with --layout $l (no quaternions)' ]"
done
run "$AXXB" --layout quat --quat-tol 0.5 $GOLDEN/sim-eye-in-hand.txt
check "--layout quat: --quat-tol read, no warning" test ! -s "$T/err"
for k in 2.5 -1 101 1e999 x; do
    usage_error --gate-sigmas $k
    check "--gate-sigmas $k: the one message, with the range and why" \
        grep -q "^axxb: --gate-sigmas: expected 0 (the gate off) or a number in \[3, 100\] (a narrower gate shrinks its own noise scales), got '$k'" "$T/err"
done
# zero tolerances are legal, and refuse what a decimal print gives: said at once
run "$AXXB" --quat-tol 0 /dev/null
check "--quat-tol 0: a warning that printed quaternions are rarely exact" \
    grep -q "warning: --quat-tol 0 accepts only quaternions of exactly unit norm" "$T/err"
run "$AXXB" --orthonormal-tol 0 /dev/null
check "--orthonormal-tol 0: a warning too (a quaternion's rotation is orthonormal to rounding)" \
    grep -q "warning: --orthonormal-tol 0 accepts only rotation blocks orthonormal" "$T/err"
run "$AXXB" --quat-tol 1e-6 /dev/null
check "a usual --quat-tol: no warning" test ! -s "$T/err"
# a value the library would refuse is refused by the flag, with its range
usage_error --min-conditioning 1e-8
check "--min-conditioning below the library's 1e-7: the range is named" \
    grep -q "^axxb: --min-conditioning: expected a finite number in \[1e-07, 1), got '1e-8'" "$T/err"
# degrees so few that they are 0 in radians, which the library refuses: refused by the
# flag, with the range and the least value taken (it was "the library refused the
# options", naming no flag)
usage_error --keyframe-deg 4.9e-324
check "--keyframe-deg 4.9e-324: 0 in radians, the flag and its range named" \
    grep -q "^axxb: --keyframe-deg: expected a finite number in (0, 180\] that is more than 0 in radians, as the library needs: 1.4328e-322 or more, got '4.9e-324'\$" "$T/err"
run "$AXXB" --keyframe-deg 1.4328e-322 /dev/null
check "--keyframe-deg at the least value the message gives: taken" test "$rc" = 1 -a ! -s "$T/err"
usage_error --max-translation inf
check "--max-translation inf: the message does not offer inf" \
    grep -q "expected a finite number in (0, inf), got 'inf'" "$T/err"
# a subnormal value is a value (strtod's ERANGE on underflow is no error), as in lines
run "$AXXB" --alpha-deg 1e-320 --mode paper /dev/null
check "a subnormal flag value is taken, as the stream reader takes it" \
    sh -c "[ $rc = 1 ] && ! grep -q 'expected a finite number' '$T/err'"
usage_error --alpha-deg 1e999
usage_error --search-cap 4294967296
usage_error --search-cap -1
usage_error --orthonormal-tol 0.2
usage_error --min-conditioning 1
usage_error --quat-tol -1
usage_error --quat-tol nan
usage_error --layout euler
usage_error --format xml
usage_error "$T/does-not-exist.txt"
usage_error "$T"
usage_error "$T/does-not-exist.txt" tests/cli/golden/sim-eye-in-hand.txt
usage_error --alpha-deg=
for args in "--stations 0" "--seed -3" "--mount x" "--outliers 1.5" "--scale 0" \
    "--camera-input maybe" "--digits 18" "--rot-noise -1" "--rot-noise 0.31" "--frobnicate" \
    "--trans-noise 1e300" "--scale 1e40"; do
    # shellcheck disable=SC2086
    run "$SIM" $args
    check "axxb-sim $args: exit 2" test "$rc" = 2 -a ! -s "$T/out"
done
# the largest noise and scale allowed write lines that axxb reads (1e300 wrote none)
"$SIM" --stations 20 --trans-noise 1e6 --scale 1e12 >"$T/sim-max.txt"
run "$AXXB" "$T/sim-max.txt"
check "axxb-sim at its largest --trans-noise and --scale: no line refused" \
    test "$(summary_field "$T/out" lines_skipped)" = 0

# ---- exit codes 0 and 1 ------------------------------------------------------------------
run "$AXXB" </dev/null
check "empty input: exit 1" test "$rc" = 1
check "empty input: status too_few_motions" test "$(summary_field "$T/out" status)" = too_few_motions
check "empty input: X null" test "$(summary_X "$T/out")" = null
printf '# only a comment\n\n   \n' >"$T/comments.txt"
run "$AXXB" "$T/comments.txt"
check "comments only: exit 1" test "$rc" = 1
sed -n 1,8p $GOLDEN/sim-eye-in-hand.txt >"$T/three.txt"
run "$AXXB" "$T/three.txt"
check "three samples: exit 1" test "$rc" = 1 -a "$(summary_field "$T/out" samples_used)" = 3
# with the gate off they fit X exactly: ok, but nothing measured the noise
# with SIGPIPE ignored, a reader that went away stops both programs at their next
# write (they ran on through all of their input, or for ever on a live one)
(trap '' PIPE; "$SIM" --stations 100000000 2>"$T/sim-err" | head -n 1 >/dev/null)
check "axxb-sim, SIGPIPE ignored: stops at the failed write" grep -q '^axxb-sim: write error: Broken pipe$' "$T/sim-err"
"$SIM" --stations 20000 >"$T/long.txt"
(trap '' PIPE; "$AXXB" "$T/long.txt" 2>"$T/axxb-err" | head -n 1 >/dev/null)
check "axxb, SIGPIPE ignored: stops at the failed write" grep -q '^axxb: write error: Broken pipe$' "$T/axxb-err"
# matrices printed with 6 digits need a wider --orthonormal-tol: said, and it reads them
"$SIM" --layout matrix --digits 6 >"$T/m6.txt" 2>"$T/sim-err"
check "axxb-sim --layout matrix --digits 6: warns with the tolerance to use" \
    grep -q 'read them with axxb --orthonormal-tol 1e-5$' "$T/sim-err"
run "$AXXB" --layout matrix --orthonormal-tol 1e-5 "$T/m6.txt"
check "6-digit matrices with --orthonormal-tol 1e-5: no line refused" test ! -s "$T/err"
# The tolerance advised is one axxb takes, and reads the lines with (1 digit advised
# --orthonormal-tol 1e-0, a usage error); at 1 digit no tolerance it takes does: said
for d in 1 2 3 4 5 6; do
    for l in matrix quat; do
        "$SIM" --stations 100 --seed 2 --layout $l --digits $d >"$T/dig.txt" 2>"$T/sim-err"
        flag=--orthonormal-tol && [ $l = quat ] && flag=--quat-tol
        tol=$(sed -n "s/.*read them with axxb $flag \([^ ]*\)\$/\1/p" "$T/sim-err")
        [ -n "$tol" ] || continue
        run "$AXXB" --layout $l $flag "$tol" "$T/dig.txt"
        check "axxb-sim --layout $l --digits $d: the advised $flag $tol is taken, no line refused" \
            sh -c "[ $rc != 2 ] && [ ! -s '$T/err' ]"
    done
done
"$SIM" --stations 100 --seed 2 --layout matrix --digits 1 >"$T/dig.txt" 2>"$T/sim-err"
check "axxb-sim --layout matrix --digits 1: no tolerance advised, said it cannot be met" \
    sh -c "! grep -q 'read them with' '$T/sim-err' &&
        grep -q 'beyond any --orthonormal-tol axxb takes (at most 0.1).*give --digits 2 or more\$' '$T/sim-err'"
run "$AXXB" --layout matrix --orthonormal-tol 0.1 "$T/dig.txt"
check "1-digit matrices: even --orthonormal-tol 0.1 refuses lines, as said" \
    grep -q 'rotation block is not orthonormal within tolerance' "$T/err"
for tool in "$AXXB" "$SIM" "$SCORE"; do
    run "$tool" --help
    check "$tool --help: an 'Exit status:' paragraph" grep -q '^Exit status: 0 ' "$T/out"
done
# a file name that is not UTF-8 still gives valid JSON: its bad byte as U+FFFD, the
# rest (here an e-acute) as it is
bad_name="$T/bad$(printf '\377')-$(printf '\303\251').txt"
"$SIM" --stations 30 >"$bad_name"
run "$AXXB" --gate-sigmas 0 "$bad_name"
check "a file name that is not UTF-8: U+FFFD in the JSON, no raw byte" sh -c \
    "grep -q 'bad\\\\ufffd-$(printf '\303\251').txt' '$T/out' && ! LC_ALL=C grep -q \"\$(printf '\377')\" '$T/out'"
# a failed read names its cause (the errno was lost: "Success")
mkdir -p "$T/a-dir"
run "$AXXB" - <"$T/a-dir"
check "a read error names its cause" grep -q '^axxb: <stdin>: read error: Is a directory$' "$T/err"
# and it is an input error: exit 2 and the summary counts it, whatever the part read
# gave (an ok estimate from the part before exited 0, as if the input had been whole)
run "$AXXB" $GOLDEN/sim-eye-in-hand.txt - <"$T/a-dir"
check "a read error after an ok estimate: exit 2, the summary counts it" \
    test "$rc" = 2 -a "$(summary_field "$T/out" read_errors)" = 1 -a \
    "$(summary_field "$T/out" status)" = ok
check "a read error: said on stderr, naming the input" \
    test "$(cat "$T/err")" = "axxb: <stdin>: read error: Is a directory"
run "$AXXB" --format text $GOLDEN/sim-eye-in-hand.txt - <"$T/a-dir"
check "a read error, text: exit 2, the summary says the input was read in part" \
    sh -c "[ $rc = 2 ] && grep -q '^  read errors 1: the input was read in part only' '$T/out'"
run "$AXXB" $GOLDEN/sim-eye-in-hand.txt
check "no read error: no read_errors key" test -z "$(grep read_errors "$T/out")"
# axxb-score too: a stream or an output it cannot read is a read error, exit 2 (it said
# "no summary in axxb's output" of an unreadable output, exit 1)
run "$SCORE" $GOLDEN/sim-eye-in-hand.txt - <"$T/a-dir"
check "axxb-score: an unreadable output is a read error, exit 2" \
    sh -c "[ $rc = 2 ] && grep -q '^axxb-score: <stdin>: read error: Is a directory\$' '$T/err'"
# a stream in millimetres with rule 3's d in metres: no motion is used, and the
# summary's stderr says why
"$SIM" --stations 100 --seed 4 | awk '!/^#/ && NF >= 15 {
    $2 *= 1000; $3 *= 1000; $4 *= 1000; $9 *= 1000; $10 *= 1000; $11 *= 1000 } { print }' \
    >"$T/millimetres.txt"
run "$AXXB" "$T/millimetres.txt"
check "millimetres, d in metres: exit 1 and a hint to give d in millimetres" test "$rc" = 1
check "millimetres: the hint" grep -q 'if the stream is in millimetres, give --max-translation 2000' "$T/err"
run "$AXXB" --max-translation 2000 "$T/millimetres.txt"
check "millimetres, d in millimetres: ok, no hint" test "$rc" = 0 -a ! -s "$T/err"
# an estimate that stops being valid is said at once (a live reader must stop using
# it), not only in the summary: good samples, then a run of outliers only
"$SIM" --stations 200 >"$T/good.txt"
"$SIM" --stations 400 --outliers 1 | grep -v '^#' >"$T/all-outliers.txt"
run "$AXXB" "$T/good.txt" "$T/all-outliers.txt"
check "an estimate lost mid-stream: an estimate event with its status, X null" \
    test "$(grep '"event":"estimate"' "$T/out" | tail -n 1 | sed -n 's/.*"status":"\([a-z_]*\)".*"X":null}$/\1/p')" = inconsistent
check "an estimate lost mid-stream: exit 1, summary inconsistent" \
    test "$rc" = 1 -a "$(summary_field "$T/out" status)" = inconsistent
cp "$T/out" "$T/out.json"
run "$AXXB" --format text "$T/good.txt" "$T/all-outliers.txt"
check "an estimate lost mid-stream, text: said on its row, with its cause" grep -q 'status inconsistent (outliers): X withdrawn, until the data determine it again' "$T/out"
check "an estimate lost mid-stream, json: its cause" \
    test "$(grep '"event":"estimate"' "$T/out.json" | tail -n 1 | sed -n 's/.*"contradiction":"\([a-z]*\)".*/\1/p')" = outliers
"$SIM" --stations 3 --seed 3 >"$T/three-apart.txt" # three stations, axes apart
run "$AXXB" --gate-sigmas 0 "$T/three-apart.txt"
check "three samples, gate off: ok with sigmas null (unknown)" test "$rc" = 0 -a \
    "$(summary_field "$T/out" status)" = ok -a "$(summary_field "$T/out" sigma_rot_rad)" = null \
    -a "$(summary_field "$T/out" sigma_trans_m)" = null
run "$AXXB" $GOLDEN/sim-eye-in-hand.txt
check "simulated stream: exit 0" test "$rc" = 0 -a "$(summary_field "$T/out" status)" = ok
check "simulated stream: no stderr" test ! -s "$T/err"

# ---- golden cases ------------------------------------------------------------------------
run "$AXXB" $GOLDEN/sim-eye-in-hand.txt
normalize "$T/out" >"$T/g1"
golden "golden json" $GOLDEN/sim-eye-in-hand.jsonl "$T/g1"
run "$AXXB" --format text $GOLDEN/sim-eye-in-hand.txt
normalize "$T/out" >"$T/g2"
golden "golden text" $GOLDEN/sim-eye-in-hand.text "$T/g2"
# a stream in another layout than --layout says: every line is reported, and the end
# says which layout reads them
run "$AXXB" $GOLDEN/sim-eye-to-hand-rvec.txt
check "an rvec stream read as quat: the hint names --layout rvec" \
    grep -q "^axxb: hint: no line had the 15 numbers of --layout quat, [0-9]* had the 13 of --layout rvec: give --layout rvec$" "$T/err"
check "an rvec stream read as quat: exit 1, too_few_motions" \
    test "$rc" = 1 -a "$(summary_field "$T/out" status)" = too_few_motions
run "$AXXB" --layout matrix $GOLDEN/sim-eye-in-hand.txt
check "a quat stream read as matrix: the hint names --layout quat" \
    grep -q "^axxb: hint: .* had the 15 of --layout quat: give --layout quat$" "$T/err"
run "$AXXB" --layout rvec $GOLDEN/sim-eye-to-hand-rvec.txt
check "the right layout: no hint" test -z "$(grep 'axxb: hint' "$T/err")"
printf '0 0 0 0 0 0 0 2 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 0 0 0 0 0 0\n' >"$T/one-each.txt"
run "$AXXB" "$T/one-each.txt"
check "a line of the layout's count, if refused: no layout hint" \
    test -z "$(grep 'axxb: hint: no line had' "$T/err")"
run "$AXXB" --layout rvec --mode traditional $GOLDEN/sim-eye-to-hand-rvec.txt
normalize "$T/out" >"$T/g3"
golden "golden rvec eye-to-hand traditional" $GOLDEN/sim-eye-to-hand-rvec.jsonl "$T/g3"
check "golden rvec: header gave the mount" test "$(summary_field "$T/out" mount)" = eye-to-hand
run "$AXXB" --mode paper $GOLDEN/sim-eye-in-hand.txt
normalize "$T/out" >"$T/g5"
golden "golden json paper" $GOLDEN/sim-eye-in-hand-paper.jsonl "$T/g5"
run "$AXXB" --mode paper --format text $GOLDEN/sim-eye-in-hand.txt
normalize "$T/out" >"$T/g6"
golden "golden text paper" $GOLDEN/sim-eye-in-hand-paper.text "$T/g6"

# ---- the fused mode, the default --------------------------------------------------------
run "$AXXB" tests/cli/golden/sim-eye-in-hand.txt
check "fused: exit 0" test "$rc" = 0
check "fused: status ok" test "$(summary_field "$T/out" status)" = ok
check "fused: the default mode" test "$(summary_field "$T/out" mode)" = fused
check "fused: a sigma with every estimate" test "$(grep -c '"event":"estimate"' "$T/out")" = \
    "$(grep '"event":"estimate"' "$T/out" | grep -c '"sigma_rot_rad":[0-9]')"
check "fused: a consistency residual with every estimate" \
    test "$(grep -c '"event":"estimate"' "$T/out")" = \
    "$(grep '"event":"estimate"' "$T/out" | grep -c '"consistency_trans_m":[0-9]')"
check "fused: the gate's counts in the summary" \
    grep -q '"gate":{"samples_accepted":[0-9]*,"pending":[0-9]*,"rejected_screw":0' "$T/out"
run "$AXXB" --no-refine --gate-sigmas 0 --keyframe-deg 2 --gate-beta-deg 20 \
    $GOLDEN/sim-eye-in-hand.txt
check "fused: --no-refine and --gate-sigmas 0 run" test "$rc" = 0
run "$AXXB" --gate-sigmas 0.5 $GOLDEN/sim-eye-in-hand.txt
check "fused: --gate-sigmas between 0 and 1 is a usage error" test "$rc" = 2
run "$AXXB" --keyframe-deg 0 $GOLDEN/sim-eye-in-hand.txt
check "fused: --keyframe-deg 0 is a usage error" test "$rc" = 2
# translations only: the rotation is determined and reported, the translation is not
# (robot rotation the identity, X = (I, (0.02 0.03 0.1)), target at (0.5 0 -0.4))
awk 'BEGIN { srand(5); for (i = 0; i < 40; i++) {
    x = rand() - 0.5; y = rand() - 0.5; z = rand() - 0.5;
    printf "%d %.9f %.9f %.9f 0 0 0 1 %.9f %.9f %.9f 0 0 0 1\n", i, x, y, z,
        0.48 - x, -0.03 - y, -0.5 - z } }' >"$T/pure.txt"
run "$AXXB" "$T/pure.txt"
check "fused, translations only: status no_rotation, exit 1" \
    test "$rc" = 1 -a "$(summary_field "$T/out" status)" = no_rotation
check "fused, translations only: the rotation is reported" \
    grep -q '"status":"no_rotation","X":\[\[1,' "$T/out"
# rotation noise of degrees a pose hides motions of tens: no_motion, and the residual the
# rotations were judged against is reported, so that the status is not read as "the
# robot did not move"
"$SIM" --rot-noise 0.1 --stations 300 >"$T/noisy.txt"
run "$AXXB" "$T/noisy.txt"
check "fused, rotation noise 0.1: no_motion, with the rotation residual" \
    sh -c "[ \"$(summary_field "$T/out" status)\" = no_motion ] &&
           grep -q '\"residual_rot_rad\":0\.05' '$T/out'"
run "$AXXB" --format text "$T/noisy.txt"
check "fused, rotation noise 0.1, text: the rotation residual, in degrees" \
    grep -q '(rotation residual 3\.[0-9]* deg a component: ' "$T/out"
# a SCARA-like arm: every rotation about the base z axis, translations across it; X =
# (I, (0.02 0.03 0.1)), the target at w = (0.5 0 -0.4), aligned with the base: the
# camera sees R_z(-th) (w - p) - tx. All of X but its z translation is determined.
awk 'BEGIN { srand(7); for (i = 0; i < 40; i++) {
    th = 6 * rand() - 3; x = rand() - 0.5; y = rand() - 0.5; z = 0.2 * rand();
    c = cos(th); s = sin(th); vx = 0.5 - x; vy = -y; vz = -0.4 - z;
    printf "%d %.12f %.12f %.12f 0 0 %.12f %.12f %.12f %.12f %.12f 0 0 %.12f %.12f\n", i,
        x, y, z, sin(th / 2), cos(th / 2), c * vx + s * vy - 0.02, -s * vx + c * vy - 0.03,
        vz - 0.1, -sin(th / 2), cos(th / 2) } }' >"$T/scara.txt"
run "$AXXB" "$T/scara.txt"
check "fused, rotations about one axis with translations across it: no_axis_translation, exit 1" \
    test "$rc" = 1 -a "$(summary_field "$T/out" status)" = no_axis_translation
check "fused, SCARA-like: the unobservable axis is z" \
    grep -q '"unobservable_axis":\[[-0-9.e]*,[-0-9.e]*,1\]\|"unobservable_axis":\[[-0-9.e]*,[-0-9.e]*,0.99999' "$T/out"
check "fused, SCARA-like: X's rotation and its x, y translation are the truth's" \
    grep -q '"status":"no_axis_translation","X":\[\[1,[-0-9.e]*,[-0-9.e]*,0.0200000' "$T/out"
run "$AXXB" --format text "$T/scara.txt"
check "fused, SCARA-like, text: the part determined and the axis named" \
    sh -c "grep -q 'the part the data determine (all but the translation along the axis)' '$T/out' && grep -q 'unobservable: translation along' '$T/out'"
# fewer translations than the ring holds: none can be tested (nothing rotates), and the
# summary says so, and what to do
head -n 20 "$T/pure.txt" >"$T/pure20.txt"
run "$AXXB" --format text "$T/pure20.txt"
check "fused, 20 translations: too_few_motions, and why: nothing rotates by the gate's beta" \
    grep -q -- "--gate-beta-deg (10 deg) or more" "$T/out"
check "fused, 20 translations: the ring's size and --gate-sigmas 0 named" \
    sh -c "grep -q 'once 32 samples none' '$T/out' && grep -q -- '--gate-sigmas 0' '$T/out'"
run "$AXXB" --gate-sigmas 0 "$T/pure20.txt"
check "fused, 20 translations, gate off: no_rotation" \
    test "$(summary_field "$T/out" status)" = no_rotation
# a batch too short for the gate to judge: too_few_motions, with what to do about it;
# with the gate off the same 4 samples calibrate
"$SIM" --stations 4 --seed 3 >"$T/four.txt"
run "$AXXB" --format text "$T/four.txt"
check "fused, 4 samples: too_few_motions, exit 1" test "$rc" = 1
check "fused, 4 samples: the summary names --gate-sigmas 0" grep -q -- "--gate-sigmas 0" "$T/out"
run "$AXXB" --gate-sigmas 0 "$T/four.txt"
check "fused, 4 samples, gate off: ok" test "$rc" = 0 -a "$(summary_field "$T/out" status)" = ok
run "$AXXB" $GOLDEN/bad-lines.txt
check "golden bad lines: exit 0" test "$rc" = 0
normalize "$T/out" >"$T/g4"
golden "golden bad lines stdout" $GOLDEN/bad-lines.jsonl "$T/g4"
golden "golden bad lines stderr" $GOLDEN/bad-lines.err "$T/err"
sed -n 1,35p $GOLDEN/sim-eye-in-hand.txt >"$T/clean30.txt"
cp "$T/out" "$T/bad-lines.out"
run "$AXXB" "$T/clean30.txt"
check "bad lines mixed in: X bit-identical to the clean stream" \
    test "$(summary_X "$T/bad-lines.out")" = "$(summary_X "$T/out")"
estimates_sans_place "$T/bad-lines.out" >"$T/e1"
estimates_sans_place "$T/out" >"$T/e2"
check "bad lines mixed in: every estimate event identical" cmp -s "$T/e1" "$T/e2"

# ---- --batch: the final estimate refined over every sample used --------------------------
"$SIM" --stations 120 --seed 5 >"$T/sim120.txt"
run "$AXXB" "$T/sim120.txt"
online_X=$(summary_X "$T/out")
run "$AXXB" --batch "$T/sim120.txt"
check "--batch, 120 samples: exit 0 and the refinement ok with all 120 in the fit" \
    sh -c "[ $rc = 0 ] && grep -q '\"batch\":{\"status\":\"ok\",\"robot_rot_rad\":[0-9.e-]*,\"camera_rot_rad\":[0-9.e-]*,\"trans_m\":[0-9.e-]*,\"samples_used\":120,' '$T/out'"
check "--batch, 120 samples: the summary's X is the refined one" \
    test "$(summary_X "$T/out")" != "$online_X"
cp "$T/out" "$T/batch120.out"
# bad lines among them: nothing lost, the same refined X bit for bit
awk 'NR % 10 == 3 { print "1 2 3"; print "0 nan 0 0 0 0 0 1 0 0 0 0 0 0 1" } { print }' \
    "$T/sim120.txt" >"$T/sim120-bad.txt"
run "$AXXB" --batch "$T/sim120-bad.txt"
check "--batch with bad lines mixed in: the refined X bit-identical" \
    test "$(summary_X "$T/out")" = "$(summary_X "$T/batch120.out")"
run "$AXXB" --batch --format text "$T/sim120.txt"
check "--batch, text: the summary says what the refinement measured" \
    grep -q '^  batch: refined over all samples (120 in the fit, 0 left out, 0 repeats); noise a axis: robot' "$T/out"
sed -n 1,35p $GOLDEN/sim-eye-in-hand.txt >"$T/batch30.txt"
run "$AXXB" "$T/batch30.txt"
online_X=$(summary_X "$T/out")
run "$AXXB" --batch "$T/batch30.txt"
check "--batch, 30 samples: too few for the fit, the online X stands" \
    sh -c "[ $rc = 0 ] && grep -q '\"batch\":{\"status\":\"too_few_motions\",\"samples_used\":30,' '$T/out' && [ '$(summary_X "$T/out")' = '$online_X' ]"
run "$AXXB" --batch --format text "$T/batch30.txt"
check "--batch, 30 samples, text: it needs 50" \
    grep -q '^  batch: not refined: 30 samples in the fit, it needs 50$' "$T/out"
run "$AXXB" --batch /dev/null
check "--batch, no samples: exit 1 and no start for the refinement" \
    sh -c "[ $rc = 1 ] && grep -q '\"batch\":{\"status\":\"no_start\"' '$T/out'"
run "$ASAN" --batch "$T/sim120-bad.txt"
check "--batch under the sanitizers: clean" sanitizer_clean "$T/err"
check "--batch under the sanitizers: the same X" \
    test "$(summary_X "$T/out")" = "$(summary_X "$T/batch120.out")"
usage_error --batch --mode paper
usage_error --batch --mode traditional
usage_error --batch --unknown-scale
usage_error --batch --camera-input motions

# ---- every class of bad input, one line at a time, by both builds ----------------------------
# The base stream; each case inserts one bad line after line 20 and expects that line
# reported as FILE:21 with the reason, skipped, and the estimate unchanged to the bit.
BASE=$GOLDEN/sim-eye-in-hand.txt
run "$AXXB" $BASE
base_X=$(summary_X "$T/out")
base_used=$(summary_field "$T/out" samples_used)

# bad_case BIN NAME REASON (a grep -E pattern) : the bad line is in $T/line
bad_case() {
    f="$T/bad-q-$2.txt"
    { sed -n 1,20p $BASE; cat "$T/line"; sed -n '21,$p' $BASE; } >"$f"
    run "$1" "$f"
    ok=1
    [ "$rc" = 0 ] || { ok=0; echo "  exit $rc"; }
    [ "$(wc -l <"$T/err")" -eq 1 ] || { ok=0; echo "  stderr:"; head -n 5 "$T/err"; }
    grep -q -E "^axxb: $f:21: $3\$" "$T/err" || { ok=0; echo "  stderr: $(head -c 300 "$T/err")"; }
    [ "$(summary_field "$T/out" lines_skipped)" = 1 ] || { ok=0; echo "  lines_skipped"; }
    [ "$(summary_field "$T/out" samples_used)" = "$base_used" ] || { ok=0; echo "  used"; }
    [ "$(summary_X "$T/out")" = "$base_X" ] || { ok=0; echo "  X differs"; }
    sanitizer_clean "$T/err" || ok=0
    if [ $ok = 1 ]; then pass; else fail "bad input '$2' ($1)"; fi
}

good_q='0.1 0.2 0.3 0 0 0 1'
bad_cases() { # BIN
    printf '1 2 3 4 5 6 7 8 9 10 11 12 13 14\n' >"$T/line"
    bad_case "$1" fields-14 'expected 15 numbers \(--layout quat\), found 14'
    printf '1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16\n' >"$T/line"
    bad_case "$1" fields-16 'expected 15 numbers \(--layout quat\), found 16'
    awk 'BEGIN { for (i = 0; i < 5000; i++) printf "%d ", i; print "" }' >"$T/line"
    bad_case "$1" fields-5000 'expected 15 numbers \(--layout quat\), found more than 25'
    printf '5 %s 0.1 abc 0 0 0 1\n' "$good_q" >"$T/line"
    bad_case "$1" not-a-number 'field 10 is not a number: "abc"'
    printf '5 %s %s garbage\n' "$good_q" "$good_q" >"$T/line"
    bad_case "$1" extra-word 'field 16 is not a number: "garbage"'
    printf '5 0.1 0.2 0.3 nan 0 0 1 %s\n' "$good_q" >"$T/line"
    bad_case "$1" nan 'T_base_gripper: input contains NaN or infinity'
    printf '5 %s 0.1 0.2 -inf 0 0 0 1\n' "$good_q" >"$T/line"
    bad_case "$1" inf 'T_camera_target: input contains NaN or infinity'
    printf 'NaN %s %s\n' "$good_q" "$good_q" >"$T/line"
    bad_case "$1" nan-time 'time t is not finite'
    printf '5 1e309 0.2 0.3 0 0 0 1 %s\n' "$good_q" >"$T/line"
    bad_case "$1" overflow 'field 2 is out of the range of a double: "1e309"'
    printf '5 %s 0.1 0.2 1%0400d 0 0 0 1\n' "$good_q" 0 >"$T/line"
    bad_case "$1" overflow-digits 'field 11 is out of the range of a double: "1[0]{23}\.\.\."'
    printf '5 1e155 0.2 0.3 0 0 0 1 %s\n' "$good_q" >"$T/line"
    bad_case "$1" too-large 'T_base_gripper: translation coordinate beyond 1e30'
    printf '5 0.1 0.2 0.3 0 0 0 1.1 %s\n' "$good_q" >"$T/line"
    bad_case "$1" quat-norm 'T_base_gripper: quaternion is not of unit norm within tolerance \(norm 1\.1, off by 0\.1; --quat-tol is 1e-06\)'
    printf '5 %s 0.1 0.2 0.3 0 0 0 1.000002\n' "$good_q" >"$T/line"
    bad_case "$1" quat-just-over 'T_camera_target: quaternion is not of unit norm within tolerance \(norm 1\.000002, off by 2e-06; --quat-tol is 1e-06\)'
    printf '5 0 0 0 0 0 0 0 %s\n' "$good_q" >"$T/line"
    bad_case "$1" quat-zero 'T_base_gripper: quaternion is zero \(norm 0\): no rotation, whatever --quat-tol'
    printf '5 0 0 0 1e-200 0 0 1e-200 %s\n' "$good_q" >"$T/line" # its norm underflows
    bad_case "$1" quat-zero-norm 'T_base_gripper: quaternion is zero \(norm 0\): no rotation, whatever --quat-tol'
    printf '5 0.1\0000.2 0.3 0 0 0 1 %s\n' "$good_q" >"$T/line"
    bad_case "$1" nul-byte 'NUL byte at byte 6 \(binary data\?\)'
    head -c 3000 "$SIM" >"$T/line" # an ELF binary: NUL bytes, no line structure
    printf '\n' >>"$T/line"
    tr -d '\n\r' <"$T/line" >"$T/line2" && printf '\n' >>"$T/line2" && mv "$T/line2" "$T/line"
    bad_case "$1" binary-garbage 'NUL byte at byte [0-9]+ \(binary data\?\)'
    printf '\377\376\001garbage 1 2\n' >"$T/line"
    bad_case "$1" high-bytes 'field 1 is not a number: "\\xff\\xfe\\x01garbage"'
    awk 'BEGIN { for (i = 0; i < 20000; i++) printf "0.123 "; print "" }' >"$T/line"
    bad_case "$1" long-line 'line longer than 65536 bytes'
    # a '#' past the limit: what is too long is the sample part, not a comment
    awk 'BEGIN { for (i = 0; i < 20000; i++) printf "0.123 "; print "# a comment" }' >"$T/line"
    bad_case "$1" long-line-comment-after 'line longer than 65536 bytes'
}
bad_cases "$AXXB"
bad_cases "$ASAN"

# Classes that only a layout can have.
layout_case() { # BIN LAYOUT NAME REASON
    f="$T/bad-$2-$3.txt"
    { sed -n 1,20p "$T/base-$2.txt"; cat "$T/line"; sed -n '21,$p' "$T/base-$2.txt"; } >"$f"
    run "$1" --layout "$2" "$T/base-$2.txt"
    want=$(summary_X "$T/out")
    run "$1" --layout "$2" "$f"
    if [ "$rc" = 0 ] && grep -q -E "^axxb: $f:21: $4\$" "$T/err" &&
        [ "$(summary_X "$T/out")" = "$want" ] && sanitizer_clean "$T/err"; then
        pass
    else
        fail "bad input '$2 $3' ($1): $(head -c 300 "$T/err")"
    fi
}
"$SIM" --stations 60 --seed 7 --layout matrix >"$T/base-matrix.txt"
"$SIM" --stations 60 --seed 7 --layout rvec >"$T/base-rvec.txt"
I='1 0 0 0.1 0 1 0 0.2 0 0 1 0.3'
for bin in "$AXXB" "$ASAN"; do
    printf '5 %s 1.1 0 0 0.1 0 1 0 0.2 0 0 1 0.3\n' "$I" >"$T/line"
    layout_case "$bin" matrix not-orthonormal \
        'T_camera_target: rotation block is not orthonormal within tolerance'
    printf '5 %s 1.000002 0 0 0.1 0 1 0 0.2 0 0 1 0.3\n' "$I" >"$T/line"
    layout_case "$bin" matrix not-orthonormal-rounding \
        'T_camera_target: rotation block is not orthonormal within tolerance \(off by 4e-06: rounding\? a matrix printed with 6 decimals can be 1\.7e-6 off, with 5 1\.7e-5; --orthonormal-tol takes such\)'
    printf '5 -1 0 0 0.1 0 1 0 0.2 0 0 1 0.3 %s\n' "$I" >"$T/line"
    layout_case "$bin" matrix reflection \
        'T_base_gripper: rotation block is a reflection \(determinant -1\)'
    printf '5 0 0 0 0.1 0 0 0 0.2 0 0 0 0.3 %s\n' "$I" >"$T/line"
    layout_case "$bin" matrix zero-rotation 'T_base_gripper: rotation block is zero'
    printf '5 %s\n' "$I" >"$T/line"
    layout_case "$bin" matrix fields 'expected 25 numbers \(--layout matrix\), found 13'
    printf '5 0.1 0.2 0.3 0 nan 0 0.1 0.2 0.3 0 0 0\n' >"$T/line"
    layout_case "$bin" rvec nan 'T_base_gripper: input contains NaN or infinity'
    printf '5 0.1 0.2 0.3 0 0 0 0.1 0.2 0.3 0 -1e300 0\n' >"$T/line"
    layout_case "$bin" rvec long 'T_camera_target: rotation vector longer than 1e6 rad'
    printf '5 0.1 0.2 0.3 0 0 0 1 0.1 0.2 0.3 0 0 0 1\n' >"$T/line"
    layout_case "$bin" rvec quat-line 'expected 13 numbers \(--layout rvec\), found 15'
done

# Every bad line at once, in one file: the estimate is the clean one, bit for bit.
{
    sed -n 1,10p $BASE
    for f in "$T"/bad-q-*.txt; do sed -n 21p "$f"; done
    sed -n '11,$p' $BASE
} >"$T/all-bad.txt"
nbad=$(ls "$T"/bad-q-*.txt | wc -l)
for bin in "$AXXB" "$ASAN"; do
    run "$bin" --layout quat "$T/all-bad.txt"
    check "all bad lines at once ($bin): X bit-identical" test "$(summary_X "$T/out")" = "$base_X"
    check "all bad lines at once ($bin): every one reported" \
        test "$(summary_field "$T/out" lines_skipped)" = "$nbad"
    check "all bad lines at once ($bin): sanitizers quiet" sanitizer_clean "$T/err"
done

# Finite but huge numbers are numbers: the library decides; nothing may crash or print
# a non-JSON number.
for bin in "$AXXB" "$ASAN"; do
    { sed -n 1,20p $BASE; printf '5 1e300 -1e300 1e308 0 0 0 1 %s\n' "$good_q"
      printf '6 %s 1e-320 1e-400 0.3 0 0 0 1\n' "$good_q"; sed -n '21,$p' $BASE; } >"$T/huge.txt"
    run "$bin" "$T/huge.txt"
    check "huge finite numbers ($bin): exit 0 or 1" test "$rc" -le 1
    check "huge finite numbers ($bin): valid numbers out" \
        test -z "$(grep -i -e nan -e inf "$T/out")"
    check "huge finite numbers ($bin): sanitizers quiet" sanitizer_clean "$T/err"
done

# ---- line ends, separators, comments, several inputs ------------------------------------------
same_X() { # NAME FILE [ARGS...]: the file's estimate is the base's, bit for bit, no line skipped
    name=$1
    file=$2
    shift 2
    run "$AXXB" "$@" "$file"
    if [ "$(summary_X "$T/out")" = "$base_X" ] && [ "$(summary_field "$T/out" lines_skipped)" = 0 ] &&
        [ "$(summary_field "$T/out" samples_used)" = "$base_used" ] && [ ! -s "$T/err" ]; then
        pass
    else
        fail "$name: $(head -c 200 "$T/err")"
    fi
}
sed 's/$/\r/' $BASE >"$T/crlf.txt"
same_X "CRLF line ends" "$T/crlf.txt"
{ printf '\357\273\277'; cat $BASE; } >"$T/bom.txt"
same_X "a UTF-8 byte-order mark before the first line" "$T/bom.txt"
# behind the mark, a first line longer than the reader's buffer: a comment still (the
# mark was kept on such a line, and the comment became a bad long line)
{ printf '\357\273\277# '; head -c 200000 /dev/zero | tr '\0' 'x'; printf '\n'; cat $BASE; } >"$T/bom-long.txt"
same_X "a byte-order mark before a first comment line of 200000 bytes" "$T/bom-long.txt"
tr '\n' '\r' <$BASE >"$T/cr.txt"
same_X "CR line ends (a lone CR ends a line)" "$T/cr.txt"
# 4 MB of lone CRs before it: each line end is found by looking at bytes near it (the
# search for a '\n' went on to the end of the buffer each time, 10 s for these)
{ head -c 4000000 /dev/zero | tr '\0' '\r'; cat "$T/cr.txt"; } >"$T/cr-many.txt"
same_X "4 MB of blank CR lines, then CR line ends" "$T/cr-many.txt"
awk '{ printf "%s%s", $0, (NR % 3 == 0 ? "\r\n" : NR % 3 == 1 ? "\r" : "\n") }' $BASE >"$T/mixed-ends.txt"
same_X "LF, CRLF and CR line ends mixed" "$T/mixed-ends.txt"
# A CR inside a sample line ends it: both halves are reported, each with its own number.
{ sed -n 1,20p $BASE; printf '5 0.1\r0.2 0.3 0 0 0 1 %s\n' "$good_q"; sed -n '21,$p' $BASE; } >"$T/cr-inside.txt"
run "$AXXB" "$T/cr-inside.txt"
if [ "$(summary_X "$T/out")" = "$base_X" ] && [ "$(wc -l <"$T/err")" -eq 2 ] &&
    grep -q "^axxb: $T/cr-inside.txt:21: expected 15 numbers (--layout quat), found 2\$" "$T/err" &&
    grep -q "^axxb: $T/cr-inside.txt:22: expected 15 numbers (--layout quat), found 13\$" "$T/err"; then
    pass
else
    fail "a CR inside a line: $(head -c 300 "$T/err")"
fi
# A last line without a line end is read (the format allows it), and a warning says the
# input may have been cut short: stdout is that of the whole file, to the byte.
run "$AXXB" $BASE
sed "s|$BASE|FILE|g" "$T/out" >"$T/base-out"
last_no=$(wc -l <$BASE)
no_line_end() { # NAME FILE: stdout the base's, stderr only the warning on the last line
    run "$AXXB" "$2"
    if sed "s|$2|FILE|g" "$T/out" | cmp -s - "$T/base-out" && [ "$(wc -l <"$T/err")" -eq 1 ] &&
        grep -q "^axxb: $2:$last_no: warning: the last line has no line end: the input may have been cut short (the line is read as it is)\$" "$T/err"; then
        pass
    else
        fail "$1: $(head -c 300 "$T/err")"
    fi
}
printf '%s' "$(cat $BASE)" >"$T/no-final-newline.txt"
no_line_end "no final newline" "$T/no-final-newline.txt"
printf '%s' "$(cat "$T/crlf.txt")" >"$T/crlf-no-final-newline.txt"
# (its last line ends at the '\r' that $(...) leaves)
same_X "CRLF, no final newline" "$T/crlf-no-final-newline.txt"
# a last line that is only a comment or blank loses nothing if cut: no warning
{ cat $BASE; printf '# the end'; } >"$T/comment-no-final-newline.txt"
same_X "a last comment line without a line end: no warning" "$T/comment-no-final-newline.txt"
{ cat $BASE; printf ' ,\t'; } >"$T/blank-no-final-newline.txt"
same_X "a last blank line without a line end: no warning" "$T/blank-no-final-newline.txt"
# A stream cut mid-number: the cut sample is used (it parses), and the warning names it.
"$SIM" --stations 60 --layout matrix --seed 2 >"$T/cut-full.txt"
head -c -12 "$T/cut-full.txt" >"$T/cut.txt"
run "$AXXB" --mode paper --layout matrix "$T/cut.txt"
check "a stream cut mid-number: exit 0, warned at its last line" sh -c "[ $rc = 0 ] &&
    grep -q '^axxb: $T/cut.txt:$(wc -l <"$T/cut-full.txt"): warning: the last line has no line end' '$T/err'"
sed -e '/^#/!s/  */,/g' $BASE >"$T/commas.txt"
same_X "comma separators" "$T/commas.txt"
sed -e '/^#/!s/  */\t/g' $BASE >"$T/tabs.txt"
same_X "tab separators" "$T/tabs.txt"
sed -e '/^#/!s/  */ ,\t /g' -e 's/^/  /' $BASE >"$T/mixed.txt"
same_X "mixed separators and indentation" "$T/mixed.txt"
awk '{ print } NR % 7 == 0 { print ""; print "# a comment"; print "\t  " }' $BASE >"$T/blank.txt"
same_X "blank lines and comments between samples" "$T/blank.txt"
awk '!/^#/ { print $0 " # trailing comment"; next } { print }' $BASE >"$T/trail.txt"
same_X "trailing comments" "$T/trail.txt"
{ sed -n 1,5p $BASE; awk 'BEGIN { printf "#"; for (i = 0; i < 100000; i++) printf "x"; print "" }'
  sed -n '6,$p' $BASE; } >"$T/long-comment.txt"
same_X "a comment longer than the line limit is still a comment" "$T/long-comment.txt"
# A sample line with a comment that takes it past the line limit: the sample is read,
# the comment skipped however long (the line was reported as too long and the sample
# lost). 70000 bytes fit the reader's buffer, 200000 do not: both of its paths.
awk '!/^#/ { n++ } !/^#/ && (n == 20 || n == 40) { printf "%s # ", $0
    for (i = 0; i < (n == 20 ? 70000 : 200000); i++) printf "c"; print ""; next } { print }' \
    $BASE >"$T/long-trailing.txt"
same_X "a sample with a trailing comment past the line limit is read" "$T/long-trailing.txt"
for bin in "$AXXB" "$ASAN"; do
    dd if="$T/long-trailing.txt" bs=7 2>/dev/null | "$bin" >"$T/out" 2>"$T/err"
    check "a sample with a long trailing comment, in 7-byte pieces ($bin): read" \
        sh -c "[ '$(summary_X "$T/out")' = '$base_X' ] && [ ! -s '$T/err' ]"
done
# A blank line (separators only) past the line limit is a blank line: skipped without a
# word, and it does not break a chain of camera motions (it was a bad line, and did).
# 70000 bytes fit the reader's buffer, 200000 do not; a sample followed by blanks past
# the limit is read whole, and blanks past the limit before a sample cut it: refused.
"$SIM" --stations 400 --camera-input motions --seed 3 >"$T/motions.txt"
run "$AXXB" --camera-input motions "$T/motions.txt"
tail -1 "$T/out" >"$T/motions-out"
for n in 70000 200000; do
    { head -100 "$T/motions.txt"; awk -v n=$n 'BEGIN { for (i = 0; i < n; i++)
        printf (i % 3 == 0 ? " " : i % 3 == 1 ? "," : "\t"); print "" }'
      tail -n +101 "$T/motions.txt"; } >"$T/long-blank.txt"
    for bin in "$AXXB" "$ASAN"; do
        run "$bin" --camera-input motions "$T/long-blank.txt"
        check "a blank line of $n bytes ($bin): skipped, the chain unbroken" \
            sh -c "tail -1 '$T/out' | cmp -s - '$T/motions-out' && [ ! -s '$T/err' ]"
    done
    dd if="$T/long-blank.txt" bs=7 2>/dev/null | "$AXXB" --camera-input motions >"$T/out" 2>"$T/err"
    check "a blank line of $n bytes, in 7-byte pieces: skipped" \
        sh -c "tail -1 '$T/out' | cmp -s - '$T/motions-out' && [ ! -s '$T/err' ]"
done
awk '!/^#/ { n++ } !/^#/ && (n == 20 || n == 40) { printf "%s", $0
    for (i = 0; i < (n == 20 ? 70000 : 200000); i++) printf " "; print ""; next } { print }' \
    $BASE >"$T/long-trailing-blank.txt"
same_X "a sample followed by blanks past the line limit is read" "$T/long-trailing-blank.txt"
{ sed -n 1,20p $BASE; head -c 70000 /dev/zero | tr '\0' ' '; sed -n 21p $BASE
  sed -n '21,$p' $BASE; } >"$T/long-lead-blank.txt"
run "$AXXB" "$T/long-lead-blank.txt"
check "blanks past the line limit, then a sample: refused as too long" sh -c \
    "[ '$(summary_X "$T/out")' = '$base_X' ] &&
     grep -q '^axxb: $T/long-lead-blank.txt:21: line longer than 65536 bytes\$' '$T/err'"
{ cat $BASE; head -c 200000 /dev/zero | tr '\0' ' '; } >"$T/long-no-final-newline.txt"
same_X "a last long line of blanks without a line end: skipped, no warning" \
    "$T/long-no-final-newline.txt"
# Long comments between the samples, read through a pipe in 7-byte writes: lines cross
# the reader's read boundaries everywhere (the fuzz target checks this exhaustively).
awk '{ print } !/^#/ { for (i = 1; i <= 5; i++) { printf "#"; n = (NR * i * 97) % 3000
     for (j = 0; j < n; j++) printf "-"; print "" } }' $BASE >"$T/boundaries.txt"
run "$AXXB" "$T/boundaries.txt"
check "long comments between samples" test "$(summary_X "$T/out")" = "$base_X"
dd if="$T/boundaries.txt" bs=7 2>/dev/null | "$AXXB" >"$T/out" 2>"$T/err"
check "input in 7-byte pieces" test "$(summary_X "$T/out")" = "$base_X"
# A binary blob in the middle of a stream: many bad lines, the estimate unchanged.
{ sed -n 1,20p $BASE; head -c 20000 "$SIM"; printf '\n'; sed -n '21,$p' $BASE; } >"$T/blob.txt"
for bin in "$AXXB" "$ASAN"; do
    run "$bin" "$T/blob.txt"
    check "binary blob ($bin): X bit-identical" test "$(summary_X "$T/out")" = "$base_X"
    check "binary blob ($bin): reported" test "$(summary_field "$T/out" lines_skipped)" -ge 1
    check "binary blob ($bin): sanitizers quiet" sanitizer_clean "$T/err"
done

sed -n 1,30p $BASE >"$T/part1.txt"
sed -n '31,$p' $BASE >"$T/part2.txt"
run "$AXXB" "$T/part1.txt" "$T/part2.txt"
check "two files are one stream" test "$(summary_X "$T/out")" = "$base_X"
run "$AXXB" "$T/part1.txt" - <"$T/part2.txt"
check "a file then '-' (stdin)" test "$(summary_X "$T/out")" = "$base_X"
run "$AXXB" <$BASE
check "stdin" test "$(summary_X "$T/out")" = "$base_X"
check "stdin is named <stdin>" grep -q '"file":"<stdin>"' "$T/out"
run "$AXXB" -- $BASE
check "-- ends the options" test "$(summary_X "$T/out")" = "$base_X"

# Quaternion tolerance: 1e-6 by default, as documented; all real files pass it.
scale_q() { # FACTOR ALL: quaternion fields scaled at full precision, the camera's too if ALL=1
    awk -v f="$1" -v all="$2" '!/^#/ { for (i = 5; i <= 15; i++) if (i <= 8 || (all && i >= 12))
        $i = sprintf("%.17g", $i * f) } { print }' $BASE
}
scale_q 1.0000005 1 >"$T/q-within.txt"
run "$AXXB" "$T/q-within.txt"
check "quaternions 5e-7 off unit: normalised, accepted" \
    test "$rc" = 0 -a "$(summary_field "$T/out" lines_skipped)" = 0
scale_q 1.000002 0 >"$T/q-over.txt"
run "$AXXB" "$T/q-over.txt"
check "quaternions 2e-6 off unit: rejected" \
    test "$rc" = 1 -a "$(summary_field "$T/out" samples_used)" = 0
run "$AXXB" --quat-tol 1e-5 "$T/q-over.txt"
check "--quat-tol 1e-5 accepts them" test "$rc" = 0 -a "$(summary_field "$T/out" lines_skipped)" = 0
# a zero quaternion is no rotation whatever the tolerance, and said so (at --quat-tol 1
# and up its "off by 1" was "not of unit norm within tolerance" of 1)
{ sed -n 1,20p $BASE; printf '5 %s 0.1 0.2 0.3 0 0 0 0\n' "$good_q"; sed -n '21,$p' $BASE; } >"$T/q-zero.txt"
for tol in 1 2.5; do
    run "$AXXB" --quat-tol $tol "$T/q-zero.txt"
    check "a zero quaternion, --quat-tol $tol: refused as zero" test "$(cat "$T/err")" = \
        "axxb: $T/q-zero.txt:21: T_camera_target: quaternion is zero (norm 0): no rotation, whatever --quat-tol"
    check "a zero quaternion, --quat-tol $tol: skipped, the rest read" \
        test "$(summary_field "$T/out" lines_skipped)" = 1 -a "$(summary_field "$T/out" samples_used)" = "$base_used"
done

# ---- layouts, mounts, modes, accuracy -----------------------------------------------------
exact() { # MOUNT LAYOUT: noise-free, full precision: X recovered to rounding
    "$SIM" --stations 100 --seed 21 --mount "$1" --layout "$2" --rot-noise 0 --trans-noise 0 \
        --digits 17 >"$T/exact.txt"
    "$AXXB" --mount "$1" --layout "$2" "$T/exact.txt" >"$T/exact.jsonl"
    "$SCORE" --max-rot-deg 1e-9 --max-trans-m 1e-12 "$T/exact.txt" "$T/exact.jsonl" >"$T/score"
}
for m in eye-in-hand eye-to-hand; do
    for l in quat rvec matrix; do
        check "noise-free $m $l: X to rounding" exact $m $l
    done
done
"$SIM" --stations 400 --seed 5 --mount eye-to-hand >"$T/e2h.txt"
"$AXXB" "$T/e2h.txt" >"$T/e2h.jsonl" 2>"$T/err"
check "eye-to-hand from the header (auto)" test "$(summary_field "$T/e2h.jsonl" mount)" = eye-to-hand
{ printf '\357\273\277# mount: eye-to-hand\n'; grep -v '^# mount' "$T/e2h.txt"; } >"$T/e2h-bom.txt"
run "$AXXB" "$T/e2h-bom.txt"
check "a first-line mount header behind a byte-order mark is read" \
    test "$(summary_field "$T/out" mount)" = eye-to-hand
check "a first-line mount header behind a byte-order mark: the same X" \
    test "$(summary_X "$T/out")" = "$(summary_X "$T/e2h.jsonl")"
check "eye-to-hand with the protocol's noise: within 2 deg, 2 cm" \
    "$SCORE" --max-rot-deg 2 --max-trans-m 0.02 "$T/e2h.txt" "$T/e2h.jsonl" >/dev/null
run "$SCORE" --help
check "axxb-score --help: the usage, exit 0" sh -c "[ $rc = 0 ] && grep -q '^usage: axxb-score' '$T/out'"
run "$SCORE" --bogus "$T/e2h.txt"
check "axxb-score: an unknown option is a usage error" sh -c "[ $rc = 2 ] && grep -q \"unknown option '--bogus'\" '$T/err'"
run "$SCORE" --max-rot-deg 1e-9 "$T/e2h.txt" "$T/e2h.jsonl"
check "axxb-score: over a bound, exit 1, naming that bound only" \
    sh -c "[ $rc = 1 ] && grep -q 'over the bound: rotation error above 1e-09 deg' '$T/out' && ! grep -q translation.error.above '$T/out'"
# A malformed '# reference' header is said, by file and line, exit 2 (a missing 7th
# number was read as 0, a bad header as none); commas separate, as in samples.
score_ref() { # REFERENCE-NUMBERS: the e2h stream with them as its reference, scored
    sed "s/^# reference T_base_camera:.*/# reference T_base_camera: $1/" "$T/e2h.txt" >"$T/ref.txt"
    run "$SCORE" "$T/ref.txt" "$T/e2h.jsonl"
}
refused_with() { [ "$rc" = 2 ] && [ ! -s "$T/out" ] && [ "$(cat "$T/err")" = "$1" ]; }
ref=$(sed -n 's/^# reference T_base_camera: //p' "$T/e2h.txt")
ref_line=$(grep -n '^# reference' "$T/e2h.txt" | cut -d: -f1)
for bad in "1 2 3 0 0 0|expected 7 numbers (x y z qx qy qz qw), found 6" \
    "$ref junk|field 8 is not a number: \"junk\"" \
    "$ref 5|expected 7 numbers (x y z qx qy qz qw), found 8" \
    "1 2 3 0 0 0 0.9|the quaternion's norm is 0.9, not 1 within 1e-06" \
    "nan 2 3 0 0 0 1|field 1 is not finite: nan" \
    "1e400 2 3 0 0 0 1|field 1 is out of the range of a double: \"1e400\""; do
    score_ref "${bad%%|*}"
    check "axxb-score: a malformed reference (${bad%%|*}): exit 2, said where and why" \
        refused_with "axxb-score: $T/ref.txt:$ref_line: malformed reference: ${bad#*|}"
done
score_ref "$(echo "$ref" | tr ' ' ,)"
"$SCORE" "$T/e2h.txt" "$T/e2h.jsonl" >"$T/score-plain"
check "axxb-score: a comma-separated reference is read" \
    sh -c "[ $rc = 0 ] && cmp -s '$T/out' '$T/score-plain'"
# an OUTPUT that is not axxb's JSON Lines could not be read, as --help says: exit 2
"$AXXB" --format text "$T/e2h.txt" >"$T/e2h-text.txt" 2>/dev/null
for out in /dev/null "$T/e2h-text.txt"; do
    run "$SCORE" "$T/e2h.txt" "$out"
    check "axxb-score: $out is no axxb JSON output: exit 2" sh -c "[ $rc = 2 ] &&
        grep -q '^axxb-score: $out: no summary: not axxb.s JSON Lines output' '$T/err'"
done
run "$SCORE" --help
check "axxb-score --help: an OUTPUT without a summary is exit 2" \
    sh -c "tr '\n' ' ' <'$T/out' | grep -q '2 usage error.*could not be read (an OUTPUT *without axxb.s JSON summary'"
# a summary of the other mount, and one that is only part of X, are no pass
"$SIM" --stations 100 --seed 5 >"$T/e2i.txt"
run "$SCORE" "$T/e2i.txt" "$T/e2h.jsonl"
check "axxb-score: the reference's mount against axxb's other: usage error" \
    sh -c "[ $rc = 2 ] && grep -q 'the reference is T_gripper_camera, but axxb ran eye-to-hand' '$T/err'"
awk 'BEGIN { srand(5); print "# reference T_gripper_camera: 5 5 5 0 0 0 1"
    for (i = 0; i < 40; i++) { x = rand() - .5; y = rand() - .5; z = rand() - .5
        printf "%d %.9f %.9f %.9f 0 0 0 1 %.9f %.9f %.9f 0 0 0 1\n", i, x, y, z, .48 - x, -.03 - y, -.5 - z } }' \
    >"$T/pure-translations.txt"
"$AXXB" "$T/pure-translations.txt" >"$T/pure.jsonl"
run "$SCORE" --max-rot-deg 1 "$T/pure-translations.txt" "$T/pure.jsonl"
check "axxb-score: a part of X (no_rotation) is no estimate: exit 1 whatever the bounds" \
    sh -c "[ $rc = 1 ] && grep -q 'no estimate (status no_rotation)' '$T/out'"
run "$AXXB" --mount eye-in-hand "$T/e2h.txt"
check "an explicit --mount against the header: warned" \
    grep -q "e2h.txt:4: warning: the stream says eye-to-hand, the calibration runs eye-in-hand" "$T/err"
check "an explicit --mount wins" test "$(summary_field "$T/out" mount)" = eye-in-hand
check "the wrong mount: status inconsistent, not a degenerate motion" \
    test "$(summary_field "$T/out" status)" = inconsistent
check "the wrong mount: exit 1 (no estimate)" test "$rc" = 1
check "the wrong mount, rotations that contradict: no word of units" \
    test -z "$(grep "axxb: hint: no X fits" "$T/err")"
check "the wrong mount: the summary says what contradicts AX = XB" \
    test "$(summary_field "$T/out" contradiction)" = outliers -o \
    "$(summary_field "$T/out" contradiction)" = rotations
run "$AXXB" --mount eye-in-hand --gate-sigmas 0 --format text "$T/e2h.txt"
check "the wrong mount, gate off: the text says no X fits the rotations" \
    grep -q "(no X fits the rotations: at the best X they disagree by [0-9.]* deg RMS a" "$T/out"
"$SIM" --stations 400 --seed 1 --outliers 0.5 | "$AXXB" --format text >"$T/half.txt" 2>/dev/null
check "half the samples outliers: inconsistent, and the text says the gate rejected most" \
    grep -q "(the gate rejected [0-9]* samples and accepted [0-9]*: the X of those it accepted" \
    "$T/half.txt"
"$SIM" --stations 400 --seed 1 --outliers 0.5 >"$T/half-in.txt"
run "$AXXB" "$T/half-in.txt"
check "half the samples outliers: no inconsistent event carries an X" \
    test -z "$(grep '"status":"inconsistent"' "$T/out" | grep -v '"X":null')"
check "half the samples outliers: as many ok events as the summary's calibrations" \
    test "$(grep -c '"event":"estimate".*"status":"ok"' "$T/out")" = \
    "$(summary_field "$T/out" calibrations)"
run "$AXXB" --mount eye-in-hand --format text "$T/e2h.txt"
check "the wrong mount: the text summary says what to check" \
    grep -q "no estimate: data contradict AX = XB: wrong mount, an inverted transform, camera and robot translations in different units, or mostly outliers?" "$T/out"
run "$AXXB" --mount eye-to-hand "$T/e2h.txt"
check "a matching --mount: silent" test ! -s "$T/err"
# A line refused before the first sample does not end the header: the mount, and X,
# are what they are without it (a NaN, a non-unit quaternion, a non-rigid matrix).
e2h_X=$(summary_X "$T/e2h.jsonl")
for bad in "0 0.1 0.2 nan 0 0 0 1 $good_q" "0 $good_q 0.1 0.2 0.3 0 0 0 2" "nan $good_q $good_q"; do
    { echo "$bad"; cat "$T/e2h.txt"; } >"$T/e2h-bad.txt"
    run "$AXXB" --mode paper "$T/e2h-bad.txt"
    "$AXXB" --mode paper "$T/e2h.txt" >"$T/e2h-paper.jsonl" 2>/dev/null
    check "a bad first line ($bad): the header still gives the mount" \
        test "$(summary_field "$T/out" mount)" = eye-to-hand
    check "a bad first line ($bad): X as without it" \
        test "$(summary_X "$T/out")" = "$(summary_X "$T/e2h-paper.jsonl")"
    check "a bad first line ($bad): reported, no mount warning" \
        test "$(wc -l <"$T/err")" -eq 1
done
{ echo "0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24"; \
  "$SIM" --stations 400 --seed 5 --mount eye-to-hand --layout matrix; } >"$T/e2h-m.txt"
run "$AXXB" --layout matrix "$T/e2h-m.txt"
check "a non-rigid first matrix: refused, the header still gives the mount" \
    test "$(summary_field "$T/out" mount)" = eye-to-hand
check "a non-rigid first matrix: reported" grep -q "e2h-m.txt:1: T_base_gripper: " "$T/err"
sed 's/^# mount: eye-to-hand/# mount: eye_to_hand/' "$T/e2h.txt" >"$T/e2h-typo.txt"
run "$AXXB" "$T/e2h-typo.txt"
check "a misspelt mount header: warned, by name and line" grep -q \
    "e2h-typo.txt:4: warning: unknown mount 'eye_to_hand' in the header (expected eye-in-hand or eye-to-hand); ignored" \
    "$T/err"
sed 's/^# mount: eye-to-hand/# mount: eye-to-handX/' "$T/e2h.txt" >"$T/e2h-typo.txt"
run "$AXXB" "$T/e2h-typo.txt"
check "a mount header word with more letters is unknown" grep -q "unknown mount 'eye-to-handX'" "$T/err"
check "an unknown mount header: the default mount" test "$(summary_field "$T/out" mount)" = eye-in-hand
# A mount header past the line limit is read from the bytes kept (it was dropped, and
# the other mount calibrated); one whose word the limit cuts, or whose '#' comes after
# it, is not read, and said so. 70000 bytes fit the reader's buffer, 200000 do not.
for n in 70000 200000; do
    { sed -n 1,3p "$T/e2h.txt"; printf '# mount: eye-to-hand '; head -c $n /dev/zero | tr '\0' 0
      echo; sed -n '5,$p' "$T/e2h.txt"; } >"$T/e2h-long.txt"
    run "$AXXB" "$T/e2h-long.txt"
    check "a mount header of $n bytes is read" sh -c "[ '$(summary_X "$T/out")' = '$e2h_X' ] &&
        [ '$(summary_field "$T/out" mount)' = eye-to-hand ] && [ ! -s '$T/err' ]"
done
{ sed -n 1,3p "$T/e2h.txt"; printf '# mount:'; head -c 65517 /dev/zero | tr '\0' ' '
  echo eye-to-handX; sed -n '5,$p' "$T/e2h.txt"; } >"$T/e2h-cut.txt"
run "$AXXB" "$T/e2h-cut.txt"
check "a mount header whose word the line limit cuts: warned, ignored" sh -c \
    "[ '$(summary_field "$T/out" mount)' = eye-in-hand ] && grep -q \
     '^axxb: $T/e2h-cut.txt:4: warning: the header.s mount is cut at the line limit of 65536 bytes; ignored\$' '$T/err'"
{ sed -n 1,3p "$T/e2h.txt"; head -c 70000 /dev/zero | tr '\0' ' '; echo '# mount: eye-to-hand'
  sed -n '5,$p' "$T/e2h.txt"; } >"$T/e2h-far.txt"
run "$AXXB" "$T/e2h-far.txt"
check "a comment that begins past the line limit: warned that it is not read" grep -q \
    "^axxb: $T/e2h-far.txt:4: warning: a comment begins past the line limit of 65536 bytes: not read" \
    "$T/err"
sed 's/^# mount: eye-to-hand/# Mount: eye-to-hand/' "$T/e2h.txt" >"$T/e2h-cap.txt"
run "$AXXB" "$T/e2h-cap.txt"
check "a '# Mount:' header (capital M) gives the mount too" \
    test "$(summary_field "$T/out" mount)" = eye-to-hand
# Headers are read by the syntax of the fields: a comma separates as a blank does (a
# comma-separated file's "#,mount:,eye-to-hand" was passed over, and the other mount ran)
tr ' ' , <"$T/e2h.txt" >"$T/e2h-csv.txt"
run "$AXXB" "$T/e2h-csv.txt"
check "a stream comma-separated throughout, headers too: the header's mount, the same X, silent" \
    sh -c "[ '$(summary_field "$T/out" mount)' = eye-to-hand ] &&
        [ '$(summary_X "$T/out")' = '$(summary_X "$T/e2h.jsonl")' ] && [ ! -s '$T/err' ]"
cp "$T/out" "$T/e2h-csv.jsonl"
run "$SCORE" "$T/e2h-csv.txt" "$T/e2h-csv.jsonl"
check "axxb-score: a '#,reference,T_base_camera:,...' header is read" \
    sh -c "[ $rc = 0 ] && grep -q '^T_base_camera after' '$T/out'"
sed 's/^# mount: eye-to-hand .*/# mount: eye-to-hand, camera on a stand/' "$T/e2h.txt" >"$T/e2h-comma.txt"
run "$AXXB" "$T/e2h-comma.txt"
check "a mount word ended by a comma is read" \
    sh -c "[ '$(summary_field "$T/out" mount)' = eye-to-hand ] && [ ! -s '$T/err' ]"
sed 's/^# mount: eye-to-hand .*/#,mount:,eye_to_hand,/' "$T/e2h.txt" >"$T/e2h-typo.txt"
run "$AXXB" "$T/e2h-typo.txt"
check "a comma-separated mount header of an unknown word: warned, by name and line" grep -q \
    "^axxb: $T/e2h-typo.txt:4: warning: unknown mount 'eye_to_hand' in the header" "$T/err"
{ echo "# mount: eye-in-hand"; cat "$T/e2h.txt"; } >"$T/e2h-two.txt"
run "$AXXB" "$T/e2h-two.txt"
check "two headers that disagree: warned" grep -q \
    "e2h-two.txt:5: warning: the stream said eye-in-hand (line 1), this header says eye-to-hand; the later one counts" \
    "$T/err"
check "two headers that disagree: the later one counts" \
    test "$(summary_field "$T/out" mount)" = eye-to-hand
# in two files: the earlier header is named by its file and its own line (it was
# "(line 1)", a line of the other file); the same file twice is two inputs
echo "# mount: eye-in-hand" >"$T/head-e2i.txt"
run "$AXXB" "$T/head-e2i.txt" "$T/e2h.txt"
check "two headers in two files: the earlier one by its file and line" grep -q \
    "^axxb: $T/e2h.txt:4: warning: the stream said eye-in-hand ($T/head-e2i.txt:1), this header says eye-to-hand; the later one counts\$" \
    "$T/err"
check "two headers in two files: the later one counts" \
    test "$(summary_field "$T/out" mount)" = eye-to-hand
{ echo "# mount: eye-to-hand"; echo "# mount: eye-in-hand"; } >"$T/head-both.txt"
run "$AXXB" "$T/head-both.txt" "$T/head-both.txt" "$T/e2h.txt"
check "a file of two headers given twice: the first copy's line by file and line" grep -q \
    "^axxb: $T/head-both.txt:1: warning: the stream said eye-in-hand ($T/head-both.txt:2), this header says eye-to-hand" \
    "$T/err"
# File names are shown on stderr with stream_quote's escapes: a newline in one forged a
# message line of its own, an ESC reached the terminal. The JSON "file" keeps the name.
nl=$(printf '\nx') && nl=${nl%x}
esc=$(printf '\033')
nl_name="$T/cut${nl}here.txt"
esc_name="$T/${esc}[31mred.txt"
sed '20s/^[^ ]*/nan/' "$T/e2h.txt" >"$nl_name"
echo "# mount: eye-in-hand" >"$esc_name"
for bin in "$AXXB" "$ASAN"; do
    run "$bin" "$esc_name" "$nl_name"
    check "$bin: a bad line in a file with a newline in its name: said on one line, the name escaped" \
        sh -c "[ \$(wc -l <'$T/err') = 2 ] && grep -qxF 'axxb: $T/cut\\x0ahere.txt:20: time t is not finite' '$T/err'"
    check "$bin: a header of a file with an ESC in its name: named escaped, no ESC on stderr" \
        sh -c "grep -qF '($T/\\x1b[31mred.txt:1), this header says eye-to-hand' '$T/err' && ! grep -q '$esc' '$T/err'"
    check "$bin: files with control characters in their names: the rest read, the JSON names them" \
        sh -c "[ '$(summary_field "$T/out" mount)' = eye-to-hand ] && [ $rc = 0 ] &&
            grep -qF '\"file\":\"$T/cut\\u000ahere.txt\"' '$T/out'"
done
# UTF-8 names are shown as they are, but for characters that make a name read as another:
# a right-to-left override (U+202E), a C1 control (U+009B, a CSI to some terminals),
# and bytes of no character
utf_name="$T/données-$(printf '\342\200\256')txt.-$(printf '\302\233')-$(printf '\377').txt"
sed '20s/^[^ ]*/nan/' "$T/e2h.txt" >"$utf_name"
run "$AXXB" "$utf_name"
check "a bad line in a file with UTF-8 in its name: the name as it is, overrides and C1 escaped" \
    grep -qxF "axxb: $T/données-\\xe2\\x80\\xaetxt.-\\xc2\\x9b-\\xff.txt:20: time t is not finite" "$T/err"
run "$AXXB" "$T/no${nl}such.txt"
check "a missing file with a newline in its name: one line, named escaped" \
    sh -c "[ $rc = 2 ] && grep -qxF \"axxb: cannot open '$T/no\\x0asuch.txt': No such file or directory\" '$T/err' &&
        [ \$(wc -l <'$T/err') = 2 ]"
run "$SCORE" "$esc_name" "$T/e2h.jsonl"
check "axxb-score: a stream with an ESC in its name and no reference: named escaped" \
    sh -c "[ $rc = 2 ] && grep -qxF \"axxb-score: $T/\\x1b[31mred.txt: no '# reference' header\" '$T/err'"
run "$SCORE" "$T/e2h.txt" "$nl_name"
check "axxb-score: an OUTPUT with a newline in its name that is no JSON: named escaped, one line" \
    sh -c "[ $rc = 2 ] && [ \$(wc -l <'$T/err') = 1 ] &&
        grep -qF 'axxb-score: $T/cut\\x0ahere.txt: no summary' '$T/err'"
run "$AXXB" --mode traditional $BASE
used=$(summary_field "$T/out" samples_used)
cal=$(summary_field "$T/out" calibrations)
deg=$(summary_field "$T/out" degenerate_pairs)
check "traditional: a calibration per sample from the third on" test $((cal + deg)) = $((used - 2))
check "traditional: named in the summary" test "$(summary_field "$T/out" mode)" = traditional
run "$AXXB" --alpha-deg 0 --beta-deg 0 --max-translation 1e9 --search-cap 1 \
    --orthonormal-tol 0 --min-conditioning 1e-3 $BASE
check "every flag at an edge of its range" test "$rc" -le 1
run "$AXXB" --mode paper --beta-deg=180 $BASE
check "--flag=value; beta 180 rejects every rotation" \
    test "$rc" = 1 -a "$(summary_field "$T/out" motions_accepted)" = 0

# ---- axxb-sim -----------------------------------------------------------------------------
"$SIM" --stations 50 --seed 9 >"$T/s1" && "$SIM" --stations 50 --seed 9 >"$T/s2"
check "axxb-sim: deterministic from the seed" cmp -s "$T/s1" "$T/s2"
"$SIM" --stations 50 --seed 10 >"$T/s3"
check "axxb-sim: another seed, another stream" test -n "$(cmp "$T/s1" "$T/s3")"
check "axxb-sim: mount header" grep -q '^# mount: eye-in-hand' "$T/s1"
# too few digits for axxb's quaternion tolerance: said, with the tolerance that reads them
"$SIM" --stations 300 --seed 1 --digits 5 >"$T/d5.txt" 2>"$T/d5.err"
check "axxb-sim --digits 5: warns with the --quat-tol to use" \
    grep -q "read them with axxb --quat-tol 1e-4" "$T/d5.err"
run "$AXXB" --quat-tol 1e-4 "$T/d5.txt"
check "axxb-sim --digits 5, read with --quat-tol 1e-4: no line refused" test ! -s "$T/err"
"$SIM" --stations 30 --seed 1 --digits 6 >/dev/null 2>"$T/d6.err"
check "axxb-sim --digits 6: no warning" test ! -s "$T/d6.err"
check "axxb-sim: reference header" \
    grep -q -E '^# reference T_gripper_camera:( -?[0-9.e-]+){7}$' "$T/s1"
check "axxb-sim: N samples" test "$(grep -c -v '^#' "$T/s1")" = 50
"$SIM" --stations 50 --seed 9 --mount eye-to-hand >"$T/s4"
check "axxb-sim: eye-to-hand reference" grep -q '^# reference T_base_camera:' "$T/s4"
"$SIM" --stations 300 --seed 9 --outliers 0.1 >"$T/s5"
run "$AXXB" "$T/s5"
check "axxb-sim --outliers: valid lines, axxb copes" \
    test "$rc" -le 1 -a "$(summary_field "$T/out" lines_skipped)" = 0
"$SIM" --stations 50 --seed 9 --scale 2 >"$T/s6"
check "axxb-sim --scale: camera translations doubled" awk '
    FNR == 1 { f++ } /^#/ { next }
    f == 1 { a[$1] = $9 } f == 2 && (a[$1] - $9 / 2 > 1e-9 || $9 / 2 - a[$1] > 1e-9) { bad = 1 }
    f == 2 { n++ } END { exit bad || n != 50 }' "$T/s1" "$T/s6"
"$SIM" --stations 50 --seed 9 --camera-input motions >"$T/s7"
check "axxb-sim --camera-input motions: identity first" \
    test "$(grep -v '^#' "$T/s7" | head -n 1 | awk '{ print $9, $10, $11, $12, $13, $14, $15 }')" = "0 0 0 0 0 0 1"
check "axxb-sim --camera-input motions: said in the header" grep -q 'camera motion' "$T/s7"
"$SIM" --stations 3000 --substeps 30 --seed 9 >"$T/s8"
run "$AXXB" "$T/s8"
check "axxb-sim --substeps: a camera-rate stream calibrates" test "$rc" = 0

# ---- unknown camera scale, camera motions (issue 4) -------------------------------------------
# scale_near FILE L TOL: the summary's scale is L within TOL relative
scale_near() {
    awk -v s="$(summary_field "$1" scale)" -v l="$2" -v tol="$3" \
        'BEGIN { d = s / l - 1; exit !(s != "" && d < tol && -d < tol) }'
}
usage_error --camera-input sideways
usage_error --camera-input
for ci in poses motions; do
    "$SIM" --stations 200 --seed 31 --scale 10 --camera-input $ci --rot-noise 0 \
        --trans-noise 0 --digits 17 >"$T/sc-$ci.txt"
    for m in fused paper traditional; do
        run "$AXXB" --unknown-scale --camera-input $ci --mode $m "$T/sc-$ci.txt"
        check "unknown scale, $ci, $m: exit 0, ok" \
            test "$rc" = 0 -a "$(summary_field "$T/out" status)" = ok
        check "unknown scale, $ci, $m: scale 10 to 1e-9" scale_near "$T/out" 10 1e-9
        check "unknown scale, $ci, $m: X to rounding" \
            "$SCORE" --max-rot-deg 1e-9 --max-trans-m 1e-11 "$T/sc-$ci.txt" "$T/out" >/dev/null
        check "unknown scale, $ci, $m: scale with every estimate" \
            test "$(grep -c '"event":"estimate"' "$T/out")" = \
            "$(grep '"event":"estimate"' "$T/out" | grep -c '"scale":[0-9]')"
    done
done
run "$AXXB" "$T/sc-poses.txt"
check "scale 10 without --unknown-scale: no scale field" \
    test -z "$(grep '"scale"' "$T/out")"
# a logger that holds its last value while the robot dwells writes each sample many
# times: the copies are repeats, no new measurement, and the calibration is the one of
# the stream without them, bit for bit (they used to end inconsistent, the gate's
# scales learnt on copies)
"$SIM" --stations 100 --seed 4 >"$T/dwell1.txt"
awk '/^#/ { print; next } { for (i = 0; i < 10; i++) print }' "$T/dwell1.txt" >"$T/dwell10.txt"
run "$AXXB" "$T/dwell1.txt"
dwell_X=$(summary_X "$T/out")
dwell_sigma=$(summary_field "$T/out" sigma_trans_m)
run "$AXXB" "$T/dwell10.txt"
check "every sample written 10 times: ok, exit 0" \
    test "$rc" = 0 -a "$(summary_field "$T/out" status)" = ok
check "every sample written 10 times: X and sigma as without the copies" \
    test "$(summary_X "$T/out")" = "$dwell_X" -a "$(summary_field "$T/out" sigma_trans_m)" = "$dwell_sigma"
check "every sample written 10 times: 900 repeats in the gate's counts" \
    test "$(summary_field "$T/out" repeats)" = 900
check "every sample written 10 times: samples_used counts them all" \
    test "$(summary_field "$T/out" samples_used)" = 1000
{ grep '^#' "$T/dwell1.txt"; grep -v '^#' "$T/dwell1.txt" | head -n 1 |
    awk '{ for (i = 0; i < 30; i++) print }'; } >"$T/still.txt"
run "$AXXB" --format text "$T/still.txt"
check "a robot that never moved: the text summary says the samples repeat" \
    grep -q "(29 of the 30 samples repeat the one before, bit for bit: the robot and the camera" "$T/out"
grep -v '^#' "$T/dwell1.txt" | head -n 2 >"$T/two.txt"
run "$AXXB" --format text "$T/two.txt"
check "two samples: the text summary says three are needed, not that they repeat" \
    sh -c "grep -q '(2 samples used: an estimate needs three at least)' '$T/out' &&
           ! grep -q 'repeat the one before' '$T/out'"
run "$AXXB" --format text /dev/null
check "no samples: no word of repeats" \
    sh -c "grep -q '(0 samples used: an estimate needs three at least)' '$T/out' &&
           ! grep -q 'repeat the one before' '$T/out'"
# The stream changes under the calibrator (axxb-sim --move-at): the camera moves on its
# mount halfway through. One warning names the line and says X no longer fits; the
# summary counts the change, and its X is the one after the move. A moved target keeps
# X. Without the change watch the old X stayed ok to the end.
"$SIM" --stations 400 --seed 5 --move-at 200 --move camera >"$T/moved.txt"
run "$AXXB" "$T/moved.txt"
check "camera moved: exit 0, ok, one change, X changed, the segment from after the move" \
    test "$rc" = 0 -a "$(summary_field "$T/out" status)" = ok -a \
    "$(summary_field "$T/out" stream_changes)" = 1 -a "$(summary_field "$T/out" x_changes)" = 1 \
    -a "$(summary_field "$T/out" segment_start)" -gt 200
check "camera moved: one warning, naming the line, X no longer fits" \
    sh -c "test \$(grep -c 'warning: the stream changed' '$T/err') = 1 &&
           grep -q 'moved.txt:2[0-9][0-9]: warning: the stream changed' '$T/err' &&
           grep -q 'X no longer fits them' '$T/err'"
check "camera moved: the estimate events say the old X stopped at the change" \
    sh -c "grep '\"event\":\"estimate\"' '$T/out' | grep -q '\"status\":\"too_few_motions\"'"
check "camera moved: X within 0.05 deg and 5 mm of the X after the move" \
    "$SCORE" --max-rot-deg 0.05 --max-trans-m 0.005 "$T/moved.txt" "$T/out" >/dev/null
run "$AXXB" --format text "$T/moved.txt"
check "camera moved: the text summary says it" \
    grep -q 'stream changes 1 (X changed in 1): the statistics hold samples from sample' "$T/out"
run "$AXXB" --batch "$T/moved.txt"
check "camera moved, --batch: refined over the samples since the change, near the new X" \
    sh -c "grep -q '\"batch\":{\"status\":\"ok\"' '$T/out' &&
           '$SCORE' --max-rot-deg 0.05 --max-trans-m 0.005 '$T/moved.txt' '$T/out' >/dev/null"
run "$AXXB" --batch --format text "$T/moved.txt"
check "camera moved, --batch, text: it says the refinement was over the samples since the change" \
    sh -c "grep -q '^  batch: refined over the samples since the stream.s last change (from sample 2[0-9][0-9] on; ' '$T/out' &&
           grep -q '^  X = T_gripper_camera, refined over the samples since the stream.s last change' '$T/out'"
"$SIM" --stations 400 --seed 5 --move-at 200 --move target >"$T/moved-target.txt"
run "$AXXB" "$T/moved-target.txt"
check "target moved: one change, X still fits, within 0.05 deg and 5 mm" \
    sh -c "test '$(summary_field "$T/out" stream_changes)' = 1 -a \
           '$(summary_field "$T/out" x_changes)' = 0 &&
           grep -q 'X still fits them' '$T/err' &&
           '$SCORE' --max-rot-deg 0.05 --max-trans-m 0.005 '$T/moved-target.txt' '$T/out' >/dev/null"
# The residual test allows for the estimate's own error, up to twice its noise limits:
# an early X from a few stations at camera rate is off by more where the stream goes
# next, and on a low-noise stream the good samples after it were rejected by 3-6x the
# limits (a false change called, eye-to-hand, seeds 7 and 8). Capped, so that glitches
# of a few centimetres at camera rate, where the screw test can test few motions, stay
# out (in full, one in ten camera translations 0.2 m off put an unknown scale 1.4% off).
for seed in 7 8; do
    "$SIM" --seed $seed --mount eye-to-hand --substeps 30 --stations 3000 --rot-noise 0.0002 \
        >"$T/lownoise.txt"
    run "$AXXB" --mount eye-to-hand "$T/lownoise.txt"
    check "low-noise camera-rate stream, seed $seed: ok, no change called" \
        test "$(summary_field "$T/out" status)" = ok -a "$(summary_field "$T/out" stream_changes)" = 0
done
"$SIM" --seed 5 --stations 1500 --substeps 30 --scale 0.37 |
    awk '/^#/ {print; next} {n++; if (n >= 100 && n % 10 == 0) $9 += 0.074; print}' >"$T/glitch.txt"
run "$AXXB" --unknown-scale "$T/glitch.txt"
check "camera-rate glitches (one in ten camera translations 0.2 m off): the scale within 0.5%" \
    awk -v s="$(summary_field "$T/out" scale)" 'BEGIN { exit !(s > 0.37 * 0.995 && s < 0.37 * 1.005) }'
"$SIM" --stations 400 --seed 5 | grep -v '^#' >"$T/unmoved.lines"
grep -v '^#' "$T/moved.txt" >"$T/moved.lines"
head -n 200 "$T/unmoved.lines" >"$T/unmoved.200"
head -n 200 "$T/moved.lines" >"$T/moved.200"
check "axxb-sim --move-at K: the samples before K are those without the move, not after" \
    sh -c "cmp -s '$T/unmoved.200' '$T/moved.200' && ! cmp -s '$T/unmoved.lines' '$T/moved.lines'"
for args in "--move-at 0" "--move sideways" "--move-deg 181" "--move-m -1" \
    "--stations 100 --move-at 100"; do
    # shellcheck disable=SC2086
    run "$SIM" $args
    check "axxb-sim $args: exit 2" test "$rc" = 2 -a ! -s "$T/out"
done
# 30% of the camera poses random: the outliers let in before the gate's scales settle
# make the statistics inconsistent, and they are restarted from the keyframe ring
# (fused_solve); this stream ended inconsistent for good before
"$SIM" --stations 300 --seed 21 --outliers 0.3 >"$T/poisoned.txt"
run "$AXXB" "$T/poisoned.txt"
check "30% outliers from the start: ok, with statistics restarts counted" \
    test "$rc" = 0 -a "$(summary_field "$T/out" status)" = ok -a \
    "$(summary_field "$T/out" stats_restarts)" -gt 0
check "30% outliers from the start: X within 0.05 deg and 2 mm" \
    "$SCORE" --max-rot-deg 0.05 --max-trans-m 0.002 "$T/poisoned.txt" "$T/out" >/dev/null
# camera translations in millimetres against a robot in metres (and the other way):
# the data contradict AX = XB unless the scale is unknown, and then it is found
for mm in 1000 0.001; do
    "$SIM" --stations 200 --seed 33 --scale $mm >"$T/units.txt"
    run "$AXXB" "$T/units.txt"
    check "fused, camera translations x $mm: status inconsistent, exit 1" \
        test "$rc" = 1 -a "$(summary_field "$T/out" status)" = inconsistent
    check "fused, camera translations x $mm: no estimate event says ok" \
        test -z "$(grep '"event":"estimate"' "$T/out" | grep '"status":"ok"')"
    check "fused, camera translations x $mm: the translations contradict AX = XB" \
        test "$(summary_field "$T/out" contradiction)" = translations
    check "fused, camera translations x $mm: the hint names --unknown-scale" \
        grep -q "axxb: hint: no X fits these poses: if the camera's translations are in another unit than the robot's (millimetres against metres), --unknown-scale fits it" "$T/err"
    run "$AXXB" --unknown-scale "$T/units.txt"
    check "fused, camera translations x $mm, --unknown-scale: no hint" test ! -s "$T/err"
    check "fused, camera translations x $mm, --unknown-scale: ok" \
        test "$rc" = 0 -a "$(summary_field "$T/out" status)" = ok
    check "fused, camera translations x $mm, --unknown-scale: the scale within 2%" \
        scale_near "$T/out" $mm 0.02
done
"$SIM" --stations 300 --seed 32 --scale 0.1 --camera-input motions >"$T/sc-noisy.txt"
run "$AXXB" --unknown-scale --camera-input motions <"$T/sc-noisy.txt"
normalize "$T/out" >"$T/g7"
golden "golden unknown scale, motions" $GOLDEN/sim-scale-motions.jsonl "$T/g7"
check "unknown scale, noisy motions: scale 0.1 within 2%" scale_near "$T/out" 0.1 0.02
check "unknown scale, motions: chain_restarts in the summary" \
    test "$(summary_field "$T/out" chain_restarts)" = 0
run "$AXXB" --unknown-scale --camera-input motions --format text <"$T/sc-noisy.txt"
normalize "$T/out" >"$T/g8"
golden "golden unknown scale, motions, text" $GOLDEN/sim-scale-motions.text "$T/g8"
# a bad line in the middle of a motion stream breaks the chain: the next line starts a
# new one, counted, and the estimate is made again from it
awk '!/^#/ { n++ } !/^#/ && n == 150 { $3 = "nan" } { print }' "$T/sc-noisy.txt" >"$T/sc-break.txt"
run "$AXXB" --unknown-scale --camera-input motions "$T/sc-break.txt"
check "motions, a bad line: reported and skipped" grep -q 'sc-break.txt:[0-9]*: ' "$T/err"
check "motions, a bad line: one chain restart" \
    test "$(summary_field "$T/out" chain_restarts)" = 1
check "motions, a bad line: still ok, scale within 3%" \
    test "$(summary_field "$T/out" status)" = ok -a "$rc" = 0
check "motions, a bad line: scale within 3%" scale_near "$T/out" 0.1 0.03
awk '!/^#/ { n++ } !/^#/ && n == 150 { $4 = "x" } { print }' "$T/sc-noisy.txt" >"$T/sc-break2.txt"
run "$AXXB" --unknown-scale --camera-input motions "$T/sc-break2.txt"
check "motions, a line that does not parse: a chain restart too" \
    test "$(summary_field "$T/out" chain_restarts)" = 1
# the camera rotating about its own centre (X = I, the target frame the base, the
# flange fixed at c and turning): T_camera_target = T_base_gripper^-1 = (R^T, -R^T c);
# the scale is not determined, the rotation is
awk 'BEGIN { srand(7); cx = 0.3; cy = -0.2; cz = 0.5;
    for (i = 0; i < 40; i++) {
        a = 2 * (rand() - 0.5); b = 2 * (rand() - 0.5); c = 2 * (rand() - 0.5);
        n = sqrt(1 + a * a + b * b + c * c); x = a / n; y = b / n; z = c / n; w = 1 / n;
        # R^T c: c rotated by the conjugate (u = -q.xyz): c + 2w (u x c) + 2 u x (u x c)
        ux = -x; uy = -y; uz = -z;
        kx = uy * cz - uz * cy; ky = uz * cx - ux * cz; kz = ux * cy - uy * cx;
        mx = uy * kz - uz * ky; my = uz * kx - ux * kz; mz = ux * ky - uy * kx;
        px = cx + 2 * w * kx + 2 * mx; py = cy + 2 * w * ky + 2 * my; pz = cz + 2 * w * kz + 2 * mz;
        printf "%d %.15f %.15f %.15f %.15f %.15f %.15f %.15f %.15f %.15f %.15f %.15f %.15f %.15f %.15f\n",
            i, cx, cy, cz, x, y, z, w, -px, -py, -pz, -x, -y, -z, w } }' >"$T/rot-only.txt"
for m in fused paper; do
    run "$AXXB" --unknown-scale --mode $m "$T/rot-only.txt"
    check "$m, camera rotating about its centre: status no_scale, exit 1" \
        test "$rc" = 1 -a "$(summary_field "$T/out" status)" = no_scale
    check "$m, camera rotating about its centre: the rotation (I) is reported" \
        sh -c "echo '$(summary_X "$T/out")' | tr -d '[]' | awk -F, '{ for (i = 1; i <= 12; i++)
            if ((\$i - (i % 5 == 1)) ^ 2 > 1e-18) exit 1 }'"
done
run "$AXXB" "$T/rot-only.txt"
check "fused, camera rotating about its centre, scale known: ok" test "$rc" = 0

# ---- streaming, progress, text ----------------------------------------------------------------
# An estimate must reach stdout while the input is still open (tail -f log | axxb).
mkfifo "$T/fifo"
"$AXXB" <"$T/fifo" >"$T/live.out" 2>&1 &
pid=$!
exec 3>"$T/fifo"
cat $BASE >&3 || true
i=0
while [ $i -lt 100 ] && ! grep -q '"event":"estimate"' "$T/live.out"; do
    sleep 0.05
    i=$((i + 1))
done
check "events flushed while the input is open" grep -q '"event":"estimate"' "$T/live.out"
check "no summary before the input ends" test -z "$(grep summary "$T/live.out")"
exec 3>&-
wait $pid
check "summary once the input ends" grep -q '"event":"summary"' "$T/live.out"

# A named pipe as a FILE argument: read once, as it is written.
mkfifo "$T/fifo2"
cat $BASE >"$T/fifo2" &
run timeout 20 "$AXXB" "$T/fifo2"
wait
check "a named pipe as FILE" test "$(summary_X "$T/out")" = "$base_X"

# A stdin left in non-blocking mode (O_NONBLOCK, by a launcher or a shell that shared
# it): an empty pipe is waited on, not a read error (it was one: "Resource temporarily
# unavailable", and the rest of the stream lost). perl sets the flag, then runs axxb.
if command -v perl >/dev/null 2>&1; then
    for bin in "$AXXB" "$ASAN"; do
        { sleep 0.3; sed -n 1,20p $BASE; sleep 0.3; sed -n '21,$p' $BASE; } |
            perl -e 'use Fcntl; my $f = fcntl(STDIN, F_GETFL, 0) or die;
                     fcntl(STDIN, F_SETFL, $f | O_NONBLOCK) or die; exec @ARGV or die' \
                "$bin" >"$T/out" 2>"$T/err"
        check "a non-blocking stdin ($bin): read in full, no read error" \
            sh -c "[ '$(summary_X "$T/out")' = '$base_X' ] && [ ! -s '$T/err' ]"
    done
fi

run "$AXXB" --progress $BASE
check "--progress: a status line on stderr" grep -q 'samples/s, gate accepted' "$T/err"
check "--progress: stdout unchanged" test "$(summary_X "$T/out")" = "$base_X"
check "--progress to a file: whole lines, no carriage-return redraws" \
    sh -c "! grep -q \"\$(printf '\\r')\" '$T/err' && grep -q '^axxb: .* samples/s' '$T/err'"
run "$AXXB" --mode paper --progress $BASE
check "--progress, paper: the motion counts" grep -q 'samples/s, motions accepted' "$T/err"
run "$AXXB" --format text $BASE
check "--format text: a summary" grep -q '^summary: status ok' "$T/out"

# ---- the real pose streams ----------------------------------------------------------------------
if [ ! -d "$REAL_DATA" ]; then
    fail "no real data at $REAL_DATA (expected ../shared/data/real beside the clone)"
else
    for f in "$REAL_DATA"/*.txt; do
        mount=$(sed -n 's/^# mount: \(eye-[a-z-]*\).*/\1/p' "$f" | head -n 1)
        for bin in "$AXXB" "$ASAN"; do
            run "$bin" --mount "${mount:-eye-in-hand}" "$f"
            if [ "$rc" -le 1 ] && grep -q '"event":"summary"' "$T/out" && sanitizer_clean "$T/err" &&
                [ "$(summary_field "$T/out" lines_skipped)" = 0 ]; then
                pass
            else
                fail "real data $f ($bin): exit $rc, $(head -c 200 "$T/err")"
            fi
        done
        r1=$(summary_field "$T/out" residual_rot_rad)
        r2=$(summary_field "$T/out" residual_trans_m)
        ref=""
        if grep -q '^# reference' "$f"; then
            ref=$("$SCORE" "$f" "$T/out" | sed -n 's/^  error *//p')
            ref=" vs reference: $ref"
        fi
        printf 'real: %-36s %-11s exit %s, %s, %s calibrations, residuals %.3g rad %.3g m%s\n' \
            "$(basename "$f")" "$mount" "$rc" "$(summary_field "$T/out" status)" \
            "$(summary_field "$T/out" calibrations)" \
            "${r1:-nan}" "${r2:-nan}" "$ref"
    done
fi

echo "cli: $passed passed, $failed failed"
[ "$failed" = 0 ]
