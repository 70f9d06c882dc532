#!/usr/bin/env bash
# Times whole CLI runs of `charanim animate` on every picture of one or more folders and prints
# a markdown table: the median wall time of N runs per picture, the stage timings of the run
# whose wall time is the median beside it (from --report), "other" (what no stage counts:
# the plate, the quality figures, process start and exit), then the median and worst picture.
#
#   scripts/time_runs.sh [--bin PATH] [--runs N] [--ext gif|mp4|...] [--] DIR... [-- ANIMATE ARGS]
#
# e.g. scripts/time_runs.sh ../shared/data/portraits ../shared/data/faces
#      scripts/time_runs.sh --ext mp4 ../shared/data/portraits -- --frames 48
set -euo pipefail

bin=build/charanim
runs=3
ext=gif
dirs=()
extra=()
while (($#)); do
  case "$1" in
    --bin) bin=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --ext) ext=$2; shift 2 ;;
    -h|--help) sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --) shift
        if ((${#dirs[@]})); then extra=("$@"); break; fi ;;
    *) dirs+=("$1"); shift ;;
  esac
done
((${#dirs[@]})) || { echo "usage: $0 [--bin PATH] [--runs N] [--ext EXT] DIR... [-- ARGS]" >&2; exit 2; }
[[ -x $bin ]] || { echo "no executable at $bin (build first)" >&2; exit 2; }

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
rows=$work/rows.tsv
: >"$rows"

for dir in "${dirs[@]}"; do
  for picture in "$dir"/*; do
    case "${picture,,}" in *.jpg|*.jpeg|*.png|*.webp|*.tif|*.tiff|*.bmp|*.heic|*.avif) ;; *) continue ;; esac
    name=$(basename "$picture")
    for ((i = 0; i < runs; ++i)); do
      start=$(date +%s%N)
      if ! "$bin" animate "$picture" -o "$work/out.$ext" --report "$work/r$i.json" "${extra[@]}" \
          >/dev/null 2>"$work/err"; then
        echo "failed on $picture:" >&2; cat "$work/err" >&2; exit 1
      fi
      end=$(date +%s%N)
      printf '%s\t%s\t%d\t%s\n' "$name" "$i" $(((end - start) / 1000000)) "$work/r$i.json" >>"$work/runs.tsv"
    done
    # The median run's report, kept beside its wall time.
    python3 - "$work/runs.tsv" "$name" "$rows" <<'EOF'
import json, sys
runs = [l.rstrip('\n').split('\t') for l in open(sys.argv[1]) if l.split('\t')[0] == sys.argv[2]]
runs.sort(key=lambda r: int(r[2]))
name, _, wall, path = runs[len(runs) // 2]
r = json.load(open(path))
t = r['timings_ms']
stages = ['extract', 'correspond', 'fit', 'detail', 'render', 'encode']
other = int(wall) - sum(t.get(s, 0) for s in stages)
cells = [name, f"{r['input']['width']}×{r['input']['height']}", f"{int(wall)}"]
cells += [f"{t.get(s, 0):.0f}" for s in stages] + [f"{other:.0f}"]
open(sys.argv[3], 'a').write('\t'.join(cells) + '\n')
EOF
    : >"$work/runs.tsv"
  done
done

python3 - "$rows" "$runs" <<'EOF'
import statistics, sys
rows = [l.rstrip('\n').split('\t') for l in open(sys.argv[1])]
print(f"| picture | size | wall (median of {sys.argv[2]}) | extract | correspond | fit | detail | render | encode | other |")
print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
for r in rows:
    print("| " + " | ".join(r[:2] + [r[2] + " ms"] + r[3:]) + " |")
walls = [int(r[2]) for r in rows]
if walls:
    print(f"\n{len(walls)} pictures: median {statistics.median(walls) / 1000:.2f} s, "
          f"worst {max(walls) / 1000:.2f} s, best {min(walls) / 1000:.2f} s (wall, ms in the table)")
EOF
