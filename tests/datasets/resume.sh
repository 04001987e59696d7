#!/usr/bin/env bash
# SIGKILL a generation mid-run; the rerun completes, verifies, leaves no partial or temporary file
# and equals an uninterrupted run byte for byte.
# The kill comes from the generator itself (TORSIO_DS_KILL_AFTER=N: SIGKILL right after the
# manifest shows its N-th finished trace, docs/datasets.md), not from a timer: an outside kill
# "after the first trace" cannot be placed reliably, because on a fast or idle machine the run
# finishes first. With -j 2 the other thread is somewhere inside its own trace when it comes.
set -euo pipefail
torsio=$1 specs=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
fail() { echo "FAIL: $*" >&2; echo "0 passed, 1 failed"; exit 1; }
spec=$specs/small.json
"$torsio" dataset generate "$spec" -o ref -j 2 >/dev/null
total=$(grep -c '"index":' ref/manifest.json)
rc=0
TORSIO_DS_KILL_AFTER=3 "$torsio" dataset generate "$spec" -o cut -j 2 >/dev/null 2>&1 || rc=$?
[ "$rc" = 137 ] || fail "the run was not killed (exit status $rc, want 137 = SIGKILL)"
done_=$(grep -c '"status":.*"ok"' cut/manifest.json || true)
[ "$done_" -ge 3 ] && [ "$done_" -lt "$total" ] || fail "$done_ of $total traces ok when killed"
echo "killed with $done_ of $total traces in the manifest"
if "$torsio" dataset verify cut >/dev/null 2>&1; then fail "an interrupted run verifies"; fi
"$torsio" dataset generate "$spec" -o cut -j 2 | tee log.txt
grep -q "($((total - done_)) made, $done_ kept from an earlier run" log.txt ||
    fail "the rerun did not keep the $done_ finished traces"
"$torsio" dataset verify cut >/dev/null || fail "the resumed run does not verify"
[ -z "$(find cut -name '*.tmp*')" ] || fail "temporary files left: $(find cut -name '*.tmp*')"
diff -r ref cut >/dev/null || fail "the resumed run differs from an uninterrupted one"
grep -q '"pending":.*0' cut/manifest.json || fail "pending entries left"
echo "6 passed, 0 failed"
