# normalize.awk -- golden files pin behaviour, not the last bits of LAPACK's arithmetic:
# every number is rounded to 6 significant digits, and magnitudes below 1e-9 (rounding
# noise around zero) become 0.
{
    out = ""
    s = $0
    while (match(s, /-?[0-9]+(\.[0-9]+)?([eE][-+]?[0-9]+)?/)) {
        v = substr(s, RSTART, RLENGTH) + 0
        r = (v < 1e-9 && v > -1e-9) ? "0" : sprintf("%.6g", v)
        out = out substr(s, 1, RSTART - 1) r
        s = substr(s, RSTART + RLENGTH)
    }
    print out s
}
