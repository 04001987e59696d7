#!/usr/bin/env bash
# A spec with an impossible scenario (full torque from a standstill on a Level-0 rail: above the
# adhesion peak, no steady start) records that failure with its reason and completes the rest; bad
# specs are refused before anything is simulated (no output directory), naming the key.
set -euo pipefail
torsio=$1 specs=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
fail() { echo "FAIL: $*" >&2; echo "0 passed, 1 failed"; exit 1; }
cat > imp.json <<'JSON'
{ "name": "impossible", "base": { "duration": 1, "sensors": { "fs": 1000 } },
  "splits": [ { "name": "all", "seed": 3, "count": 2 } ],
  "vary": { "start_level": { "grid": [1, 0, 0.8] } } }
JSON
rc=0
"$torsio" dataset generate imp.json -o out -j 2 >log.txt 2>err.txt || rc=$?
[ "$rc" = 1 ] || fail "exit status $rc, want 1 (some scenarios failed)"
grep -q "2 of 6 scenarios failed" err.txt || fail "no failure count: $(cat err.txt)"
nf=$(grep -c '"status":.*"failed"' out/manifest.json)
no=$(grep -c '"status":.*"ok"' out/manifest.json)
[ "$nf" = 2 ] && [ "$no" = 4 ] || fail "$nf failed, $no ok; want 2 and 4"
grep -q '"reason":.*adhesion' out/manifest.json || fail "the reason is not recorded"
[ "$(find out/all -name '00000[23].*' | wc -l)" = 0 ] || fail "files of a failed scenario"
"$torsio" dataset verify out >/dev/null || fail "a dataset with recorded failures does not verify"
# bad specs: exit 2, the key named, nothing created
bad() { # name json key
    echo "$2" > "$1.json"
    local r=0
    "$torsio" dataset generate "$1.json" -o "$1.out" 2>err.txt || r=$?
    [ "$r" = 2 ] || fail "$1: exit $r, want 2"
    grep -qF "$3" err.txt || fail "$1: message does not name $3: $(cat err.txt)"
    [ ! -e "$1.out" ] || fail "$1: output created from a bad spec"
}
s='"splits": [ { "name": "a", "seed": 1, "count": 1 } ]'
bad unknown "{ \"name\": \"x\", $s, \"vary\": { \"v0\": 3 }, \"sedd\": 4 }" "sedd: unknown key"
bad empty "{ \"name\": \"x\", $s, \"vary\": { \"v0\": { \"uniform\": [9, 3] } } }" "vary.v0.uniform"
bad negative "{ \"name\": \"x\", \"splits\": [ { \"name\": \"a\", \"seed\": 1, \"count\": -2 } ] }" \
    "splits[0].count"
bad drive "{ \"name\": \"x\", \"drives\": { \"d\": { \"builtin\": \"default\", \"perturb\": { \"chain.i\": [0.1, 0.2] } } }, $s }" \
    "drives.d: perturbed drive does not validate"
echo "12 passed, 0 failed"
