#!/usr/bin/env bash
# SIGKILL a generation mid-run; the rerun completes, verifies, leaves no partial or temporary file
# and equals an uninterrupted run byte for byte.
set -euo pipefail
torsio=$1 specs=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
fail() { echo "FAIL: $*" >&2; echo "0 passed, 1 failed"; exit 1; }
# small.json made longer (72 traces of 4 s instead of 12 of 2 s): on an idle machine the small set
# finishes before its manifest (rewritten at most every 0.5 s) first shows a finished trace, and
# there is nothing between the first and the last trace to kill.
spec=$work/resume.json
sed -e 's/"count": 1 }/"count": 8 }/' -e 's/"count": 2 }/"count": 12 }/' \
    -e 's/"duration": 2,/"duration": 4,/' "$specs/small.json" >"$spec"
grep -q '"count": 12' "$spec" && grep -q '"duration": 4' "$spec" || fail "could not derive the spec"
"$torsio" dataset generate "$spec" -o ref -j 2 >/dev/null
total=$(grep -c '"index":' ref/manifest.json)
killed=0
for attempt in 1 2 3; do
    rm -rf cut
    "$torsio" dataset generate "$spec" -o cut -j 1 >/dev/null 2>&1 &
    pid=$!
    done_=0
    for _ in $(seq 1 400); do # kill as soon as the manifest holds a finished trace
        done_=$(grep -c '"status":.*"ok"' cut/manifest.json 2>/dev/null || true)
        [ "${done_:-0}" -ge 1 ] && break
        sleep 0.05
    done
    if kill -KILL "$pid" 2>/dev/null; then
        wait "$pid" 2>/dev/null || true
        done_=$(grep -c '"status":.*"ok"' cut/manifest.json 2>/dev/null || true)
        if [ "${done_:-0}" -ge 1 ] && [ "${done_:-0}" -lt "$total" ]; then killed=1; break; fi
    else
        wait "$pid" || true
    fi
done
[ "$killed" = 1 ] || fail "could not kill a run between its first and its last trace"
echo "killed with ${done_:-0} of $total traces in the manifest"
if "$torsio" dataset verify cut >/dev/null 2>&1; then fail "an interrupted run verifies"; fi
"$torsio" dataset generate "$spec" -o cut -j 2 | tee log.txt
grep -q "kept from an earlier run" log.txt && ! grep -q " 0 kept" log.txt ||
    fail "the rerun kept nothing of the killed run"
"$torsio" dataset verify cut >/dev/null || fail "the resumed run does not verify"
[ -z "$(find cut -name '*.tmp*')" ] || fail "temporary files left: $(find cut -name '*.tmp*')"
diff -r ref cut >/dev/null || fail "the resumed run differs from an uninterrupted one"
grep -q '"pending":.*0' cut/manifest.json || fail "pending entries left"
echo "5 passed, 0 failed"
