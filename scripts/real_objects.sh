#!/usr/bin/env bash
# Benchmark `plan` on real objects: the first COUNT of the 1 000 procedurally generated meshes that ship
# in the pybullet wheel (pybullet_data/random_urdfs, zlib licence), then the object meshes of the
# robosuite wheel (models/assets/objects/meshes, MIT). The wheels are fetched with `pip download` into a
# cache (not committed); each object is planned with a time limit and the table is printed.
#
#   scripts/real_objects.sh [COUNT=20] [LIMIT_S=60] [CACHE=~/.cache/quadgrasp-real]
#
# Columns: faces, C(N,4) sets, exact hulls and position tests of the search, plan wall time, peak RSS,
# Q and ε_L1 (m = 4) of the best grasp, and the independent oracle's verdict when ../shared/oracle is
# there (or QUADGRASP_ORACLE points at it); then the median / p95 / max of the plan times.
set -euo pipefail
cd "$(dirname "$0")/.."
count="${1:-20}"
limit="${2:-60}"
cache="${3:-$HOME/.cache/quadgrasp-real}"
oracle="${QUADGRASP_ORACLE:-$PWD/../shared/oracle}"
mkdir -p "$cache"
# unpack_wheel PACKAGE DEST PATH_PART: fetch PACKAGE's wheel into the cache once, then extract its
# .obj/.stl files whose path contains PATH_PART under DEST
unpack_wheel() {
  ls "$cache/$1"-*.whl >/dev/null 2>&1 || python3 -m pip download -q --no-deps "$1" -d "$cache"
  python3 - "$cache" "$1" "$2" "$3" <<'PY'
import sys, zipfile, glob
cache, package, dest, part = sys.argv[1:]
with zipfile.ZipFile(sorted(glob.glob(f"{cache}/{package}-*.whl"))[-1]) as z:
    for n in z.namelist():
        if part in n and n.endswith((".obj", ".stl")):
            z.extract(n, dest)
PY
}
[ -d "$cache/pybullet_data/random_urdfs" ] || unpack_wheel pybullet "$cache" random_urdfs/
[ -d "$cache/robosuite_data" ] || unpack_wheel robosuite "$cache/robosuite_data" assets/objects/meshes/
cargo build --release --quiet
bin=target/release/quadgrasp
out=$(mktemp -d)
printf '| object | faces | sets | hulls | position tests | plan s | peak RSS MB | Q | ε_L1 | oracle |\n|---|---|---|---|---|---|---|---|---|---|\n'
robosuite="$cache/robosuite_data/robosuite/models/assets/objects/meshes"
# robosuite ships most objects as both OBJ and STL: the OBJ only (ls sorts it first)
for f in $(ls "$cache"/pybullet_data/random_urdfs/*/*.obj | head -n "$count") \
  $(ls "$robosuite"/*.stl "$robosuite"/*.obj | awk -F/ '{ n = $NF; sub(/\.[a-z]+$/, "", n); if (!seen[n]++) print }'); do
  name=$(basename "$f")
  plan="$out/$name.json"
  start=$(date +%s.%N)
  if /usr/bin/time -f "%M" -o "$out/rss" "$bin" plan "$f" --json "$plan" --time-limit "$limit" 2>"$out/err" >/dev/null; then
    wall=$(echo "$(date +%s.%N) - $start" | bc)
    verdict="-"
    if [ -f "$oracle/verify.py" ]; then
      # "passes" when the oracle saw every grasp and found nothing wrong, else what it found
      verdict=$(timeout 120 python3 "$oracle/verify.py" "$f" "$plan" 2>&1 | tail -1 | python3 -c '
import json, sys
try:
    v = json.loads(sys.stdin.read())
except ValueError:
    print("oracle failed"); sys.exit()
bad = [k for k in ("bad_surface", "bad_normal", "bad_cone", "bad_lambda", "not_force_closure") if v.get(k)]
print("passes" if not bad and v.get("max_residual", 1) <= 1e-9 else "FAILS: " + " ".join(bad))')
    fi
    python3 - "$plan" "$name" "$wall" "$(tail -1 "$out/rss")" "$verdict" <<'PY'
import json, sys
p = json.load(open(sys.argv[1])); c = p["counts"]; s = c.get("search") or {}
g = p["grasps"][0] if p["grasps"] else None
q = p["face_sets"][0]["quality"] if p["face_sets"] else float("nan")
eps = (g or {}).get("metrics", {}).get("epsilon_l1_m4", float("nan")) if g else float("nan")
print(f"| {sys.argv[2]} | {c['faces']} | {c['sets']} | {s.get('hulls', '-')} | {s.get('position_tests', '-')} | "
      f"{float(sys.argv[3]):.1f} | {int(sys.argv[4]) / 1024:.0f} | {q:.4f} | {eps:.4f} | {sys.argv[5]} |")
PY
  else
    faces=$("$bin" faces "$f" --json - 2>/dev/null | python3 -c "import json,sys; print(len(json.load(sys.stdin)['faces']))" 2>/dev/null || echo "-")
    if grep -q "time limit" "$out/err"; then
      printf '| %s | %s | | | | > %s | | | | |\n' "$name" "$faces" "$limit"
    else
      # refused: the reason, without the path
      printf '| %s | %s | | | | | | | | refused: %s |\n' "$name" "$faces" "$(sed 's/^error: [^:]*: //' "$out/err" | head -c 70)"
    fi
  fi
done | tee "$out/table"
# the distribution of the plan times (objects past the limit count as the limit)
awk -F'|' '{ t = $7; gsub(/[ >]/, "", t); if (t != "") print t }' "$out/table" | sort -g | awk '
  { a[NR] = $1 } END { if (NR) printf "\n%d planned: median %.1f s, p95 %.1f s, max %.1f s\n", NR, a[int((NR + 1) / 2)], a[int(NR * 0.95 + 0.999)], a[NR] }'
rm -rf "$out"
