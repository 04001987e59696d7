#!/usr/bin/env bash
# Recordings that start inside an event: with an offset past the adhesion drop (no protection, so
# the wheels keep slipping), the trace is offset seconds shorter, its slip label starts at sample 0,
# the manifest says starts_inside, and the truth's drop time is negative (before the recording).
set -euo pipefail
torsio=$1 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
fail() { echo "FAIL: $*" >&2; echo "0 passed, 1 failed"; exit 1; }
cat > inside.json <<'JSON'
{ "name": "inside", "base": { "duration": 2, "sensors": { "fs": 1000 } },
  "splits": [ { "name": "a", "seed": 4, "count": 1 } ],
  "vary": { "drop_time": 0.3, "drop_level": 0.1, "protection": "none",
            "offset": { "grid": [0, 0.8] } } }
JSON
"$torsio" dataset generate inside.json -o out -j 2 >/dev/null
"$torsio" dataset verify out >/dev/null || fail "verify"
python3 - <<'PY' || fail "window checks"
import json, sys
m = json.load(open("out/manifest.json"))
a, b = m["traces"]
sa = json.load(open("out/" + a["files"][-1]["path"]))
sb = json.load(open("out/" + b["files"][-1]["path"]))
ok = True
def check(c, what):
    global ok
    if not c:
        print("FAIL:", what, file=sys.stderr)
        ok = False
check(a["frames"] == 2001 and b["frames"] == 1201, "frames %d, %d" % (a["frames"], b["frames"]))
check(a["offset"] == 0 and abs(b["offset"] - 0.8) < 1e-12, "offsets")
check(not a["labels"]["starts_inside"] and b["labels"]["starts_inside"], "starts_inside")
first = min(sb["labels"], key=lambda l: l["start_sample"])
check(first["kind"] == "slip" and first["start_sample"] == 0 and first["start"] == 0, "first label")
check(all(0 <= l["start_sample"] < l["end_sample"] <= 1201 for l in sb["labels"]), "inside")
check(abs(sb["truth"]["t_drop"] - (sa["truth"]["t_drop"] - 0.8)) < 2e-3, "t_drop shifted")
check(sb["scenario"]["duration"] == 2, "the sidecar's scenario is what was simulated")
sys.exit(0 if ok else 1)
PY
echo "8 passed, 0 failed"
