#!/usr/bin/env bash
# Two shards run through GNU parallel and merged equal a single run byte for byte; the same spec
# generated twice (-j 1 and -j 2) gives identical manifests and files; all three verify.
set -euo pipefail
torsio=$1 specs=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
spec=$specs/small.json
fail() { echo "FAIL: $*" >&2; echo "0 passed, 1 failed"; exit 1; }
"$torsio" dataset generate "$spec" -o one -j 2 >/dev/null
"$torsio" dataset generate "$spec" -o again -j 1 >/dev/null
parallel --halt now,fail=1 "$torsio" dataset generate "$spec" -o shard{} --shard {}/2 -j 1 \
    '>' /dev/null ::: 1 2
grep -q '"shard":.*"1/2"' shard1/manifest.json || fail "shard 1's manifest does not say 1/2"
n1=$(grep -c '"index":' shard1/manifest.json) n2=$(grep -c '"index":' shard2/manifest.json)
[ "$n1" -gt 0 ] && [ "$n2" -gt 0 ] || fail "a shard is empty ($n1, $n2)"
"$torsio" dataset merge merged shard1 shard2 >/dev/null
diff -r one again >/dev/null || fail "two runs of one spec differ (-j 2 vs -j 1)"
diff -r one merged >/dev/null || fail "merged shards differ from the one-machine run"
cmp one/manifest.json merged/manifest.json || fail "manifests differ"
nfiles=$(find one -type f | wc -l)
[ "$nfiles" -ge 20 ] || fail "only $nfiles files"
for d in one again merged; do "$torsio" dataset verify "$d" >/dev/null || fail "verify $d"; done
# stats: the table counts what the sidecars hold, and the figure is made
"$torsio" dataset stats one --plot stats.png >stats.txt || fail "stats"
want=$(python3 -c 'import json,glob; print(sum(1 for f in glob.glob("one/*/*.json") for l in json.load(open(f))["labels"] if l["kind"]=="torsion"))')
awk '$1 == "all" { getline; print $3 }' stats.txt | grep -qx "$want" || fail "stats: torsion events, want $want: $(cat stats.txt)"
[ -s stats.png ] || fail "no figure"
# the conditions small.json varies have their tables, one row per value
for key in protection antislip.speed_source motor.decoupling sensors.lines; do
    want=$(python3 -c "import json; print(len({json.dumps(e['params']['$key']) for e in json.load(open('one/manifest.json'))['traces']}))")
    rows=$(awk -v k="$key" '$1 == k { t = 1; next } t && NF == 0 { t = 0 } t' stats.txt | wc -l)
    [ "$rows" = "$want" ] || fail "stats: $rows rows for $key, want $want: $(cat stats.txt)"
done
# merging twice into a dataset, or an incomplete set of shards, is refused
if "$torsio" dataset merge merged shard1 shard2 2>/dev/null; then fail "merge over a dataset"; fi
if "$torsio" dataset merge partial shard1 2>err.txt; then fail "merge without shard 2"; fi
grep -q "in none of the 1 directories" err.txt || fail "missing shard not named: $(cat err.txt)"
# a corrupted byte is found by verify, and the next generate makes that trace again
f=$(find one/test -name '*.flac' | head -n 1)
printf 'X' | dd of="$f" bs=1 seek=100 conv=notrunc status=none
if "$torsio" dataset verify one 2>err.txt; then fail "verify missed a corrupted file"; fi
grep -q "SHA-256" err.txt || fail "verify did not name the checksum: $(cat err.txt)"
"$torsio" dataset generate "$spec" -o one -j 2 | grep -q "1 made" || fail "rerun did not remake 1"
diff -r one again >/dev/null || fail "the remade trace differs"
echo "$nfiles files in each of 3 identical datasets; 17 passed, 0 failed"
