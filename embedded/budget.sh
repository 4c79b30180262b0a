#!/bin/sh
# budget.sh DIR [TOOL_PREFIX] -- the footprint of one cross build and its budget.
#
# DIR holds libaxxb.a, obj/*.su (-fstack-usage), obj/*.ci (-fcallgraph-info=su),
# image-axxb.elf and image-empty.elf (embedded/image.c), and sizes-*.o
# (embedded/sizes.c at each ring capacity). Prints code and data sizes, the largest
# stack frames, the deepest call chains and the struct sizes; exits 1 when the library
# breaks the budget of issue 8:
#   .text over TEXT_MAX bytes, a stack frame over FRAME_MAX bytes (or of unbounded
#   size), data or bss at all (the core has no globals), sizeof(axxb_calib) at the
#   default ring capacity over CALIB_MAX, or a reference to the heap or stdio.
set -eu

dir=$1
tool=${2:-arm-none-eabi-}
TEXT_MAX=${TEXT_MAX:-32768}
FRAME_MAX=${FRAME_MAX:-2048}
CALIB_MAX=${CALIB_MAX:-16384}
# __assert_func is what newlib's assert() calls, and it prints through stdio.
FORBIDDEN='malloc calloc realloc free printf fprintf puts sprintf snprintf fwrite fopen putchar
fputs fputc putc vprintf vfprintf vsprintf vsnprintf
stdout stderr __assert_func'

name=$(basename "$dir")
fail=0
bad() {
    echo "$name: OVER BUDGET: $*"
    fail=1
}

# size -t ends with the totals line: text data bss dec hex filename.
set -- $("${tool}size" -t "$dir/libaxxb.a" | tail -n 1)
text=$1 data=$2 bss=$3
echo "$name: libaxxb.a text $text bytes, data $data, bss $bss" \
    "(budget: text <= $TEXT_MAX, no data or bss)"
[ "$text" -le "$TEXT_MAX" ] || bad ".text is $text bytes"
[ "$data" -eq 0 ] && [ "$bss" -eq 0 ] ||
    bad "data $data, bss $bss: the core must hold no state of its own"

# image-axxb.elf minus image-empty.elf (embedded/image.c): flash is text + data.
flash() { set -- $("${tool}size" "$1" | tail -n 1); echo $(($1 + $2)); }
echo "$name: in a linked firmware (newlib-nano, --gc-sections, libm and libgcc included):" \
    "$(($(flash "$dir/image-axxb.elf") - $(flash "$dir/image-empty.elf"))) bytes of flash"

# .su lines: file:line:col:function<TAB>bytes<TAB>static|dynamic[,bounded]
echo "$name: largest stack frames (bytes; budget $FRAME_MAX each):"
cat "$dir"/obj/*.su | sort -t '	' -k2,2nr | head -n 5 | awk -F '\t' '{
    split($1, p, ":"); printf "  %6d  %-24s %s:%s\n", $2, p[4], p[1], p[2] }'
big=$(cat "$dir"/obj/*.su | awk -F '\t' -v max="$FRAME_MAX" '$2 > max || $3 == "dynamic"')
[ -z "$big" ] || bad "stack frames: $big"

# Deepest call chains from each public function, from -fcallgraph-info=su (obj/*.ci):
# node lines carry a function's frame ("N bytes"), edge lines its calls. Calls out of
# the library (libm, libgcc's soft-float, memset) count as 0: their frames are the
# C library's, a few dozen bytes on newlib.
echo "$name: deepest stack of each entry point (bytes, library frames; chain):"
cat "$dir"/obj/*.ci | awk '
    function field(line, key,   s) {
        s = substr(line, index(line, key ": \"") + length(key) + 3)
        return substr(s, 1, index(s, "\"") - 1)
    }
    function depth(f,   i, d) {
        if (f in memo) return memo[f]
        memo[f] = 0 # a cycle, if any, counts once
        for (i = 1; i <= ncalls[f]; i++) {
            d = depth(calls[f, i])
            if (d > memo[f]) { memo[f] = d; deepest[f] = calls[f, i] }
        }
        memo[f] += frame[f]
        return memo[f]
    }
    function chain(f,   s) {
        for (s = short(f); f in deepest; ) { f = deepest[f]; s = s " > " short(f) }
        return s
    }
    function short(f) { sub(/.*:/, "", f); return f }
    /^node:/ {
        t = field($0, "title")
        if (match($0, /[0-9]+ bytes/)) frame[t] = substr($0, RSTART, RLENGTH) + 0
    }
    /^edge:/ { s = field($0, "sourcename"); calls[s, ++ncalls[s]] = field($0, "targetname") }
    END {
        for (f in frame) if (f ~ /^axxb_[a-z]/) printf "  %6d  %s\n", depth(f), chain(f)
    }' | sort -k1,1nr | head -n 4

# What the library needs from outside: symbols some object uses and none defines.
"${tool}nm" -g --defined-only "$dir/libaxxb.a" | awk 'NF == 3 { print $3 }' | sort -u \
    > "$dir/defined.txt"
undef=$("${tool}nm" -u "$dir/libaxxb.a" | awk 'NF == 2 { print $2 }' | sort -u |
    comm -23 - "$dir/defined.txt")
for s in $FORBIDDEN; do
    if echo "$undef" | grep -qx "$s"; then bad "references $s"; fi
done
echo "$name: external references:" $undef

# sizes-*.o: every axxb_sizeof_X symbol is sizeof(axxb_X) bytes long, and
# axxb_sizes_ring_cap AXXB_RING_CAP bytes.
sizes() { # OBJ -> "name bytes" lines
    "${tool}nm" -S "$1" | while read -r _ size _ sym; do
        echo "${sym#axxb_sizeof_} $((0x$size))"
    done
}
for obj in "$dir"/sizes-default.o $(ls "$dir"/sizes-*.o | grep -v sizes-default.o); do
    cap=$(sizes "$obj" | awk '$1 == "axxb_sizes_ring_cap" { print $2 }')
    echo "$name: sizeof at ring capacity $cap:" $(sizes "$obj" | grep -v '^axxb_sizes_ring_cap')
done
calib=$(sizes "$dir/sizes-default.o" | awk '$1 == "calib" { print $2 }')
[ "$calib" -le "$CALIB_MAX" ] || bad "sizeof(axxb_calib) is $calib bytes"

exit $fail
