#!/usr/bin/env bash
# torsio dataset's command line: every subcommand on the shared option parser (--opt=value, "--",
# "did you mean" for a mistyped subcommand or option), the exit-code rule (0 done, 1 the work
# failed, 2 usage), -j defaulting to every core, and the progress bar drawn on a terminal only.
set -euo pipefail
torsio=$1 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
fail() { echo "FAIL: $*" >&2; echo "0 passed, 1 failed"; exit 1; }
n=0
expect() { # status message-or-empty command...
    local want=$1 text=$2 r=0
    shift 2
    "$@" >out.txt 2>err.txt || r=$?
    [ "$r" = "$want" ] || fail "$*: exit $r, want $want ($(cat err.txt))"
    [ -z "$text" ] || grep -qF -- "$text" err.txt out.txt ||
        fail "$*: no '$text' in: $(cat err.txt out.txt)"
    n=$((n + 1))
}
cat > s.json <<'JSON'
{ "name": "cli", "base": { "duration": 0.5, "sensors": { "fs": 1000 } },
  "splits": [ { "name": "a", "seed": 9, "count": 4 } ],
  "vary": { "v0": { "uniform": [2, 8] } } }
JSON
expect 2 "did you mean 'generate'" "$torsio" dataset genrate s.json -o x
expect 2 "did you mean '--output'" "$torsio" dataset generate --ouput=x s.json
[ ! -e x ] || fail "a usage error created output"
expect 2 "needs one SPEC and -o DIR" "$torsio" dataset generate s.json
expect 2 "-j" "$torsio" dataset generate -j 0 -o x s.json
expect 2 "--shard" "$torsio" dataset generate --shard=3/2 -o x s.json
expect 2 "needs a value" "$torsio" dataset generate s.json -o
expect 1 "No such file" "$torsio" dataset generate -o x missing.json
expect 1 "is a folder" "$torsio" dataset generate -o x .
echo '{ "name": "cli", "splits": [] ,}' > bad.json
expect 2 "malformed JSON" "$torsio" dataset generate -o x bad.json
[ ! -e x ] || fail "a failed generate created output"
# --opt=value and "--" before the positional argument; -j defaults to every core
expect 0 "with -j $(nproc)" "$torsio" dataset generate --output=d -- s.json
expect 0 "4 traces verified" "$torsio" dataset verify -- d
expect 2 "unknown option '--verbose'" "$torsio" dataset verify --verbose d
expect 2 "verify needs one DIR" "$torsio" dataset verify
expect 1 "manifest.json" "$torsio" dataset verify missing-dir
expect 0 "usage: torsio dataset" "$torsio" dataset merge --help
expect 2 "merge needs OUT" "$torsio" dataset merge m
expect 0 "" "$torsio" dataset merge m -- d
cmp d/manifest.json m/manifest.json || fail "merge of one complete run differs"
expect 2 "did you mean '--plot'" "$torsio" dataset stats --plto=f.png d
expect 2 "must end in .png, .svg or .pdf" "$torsio" dataset stats d --plot=f.gif
expect 0 "figure: f.svg" "$torsio" dataset stats --plot=f.svg d
grep -q "<svg" f.svg || fail "stats --plot=f.svg wrote no SVG"
expect 0 "usage: torsio dataset" "$torsio" dataset --help
expect 2 "usage: torsio dataset" "$torsio" dataset
# the progress bar: on a terminal (script(1) gives the command a pseudo-terminal) it shows the
# count, the rate and the ETA; into a file nothing. TORSIO_PROGRESS_DELAY=0 draws from the first
# trace on (the default 1 s delay would make this depend on the machine's speed).
TORSIO_PROGRESS_DELAY=0 script -qec "'$torsio' dataset generate s.json -o tty -j 1" /dev/null \
    >tty.txt </dev/null || fail "generate under a terminal: $(cat tty.txt)"
grep -q "traces/s" tty.txt && grep -q "ETA" tty.txt && grep -q "/4 traces" tty.txt ||
    fail "no progress bar on a terminal: $(cat -v tty.txt)"
TORSIO_PROGRESS_DELAY=0 "$torsio" dataset generate s.json -o file -j 1 >out.txt 2>err.txt
! grep -q "traces/s" err.txt out.txt || fail "a progress bar into a file: $(cat -v err.txt)"
n=$((n + 2))
echo "$n passed, 0 failed"
