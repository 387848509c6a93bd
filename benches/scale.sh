#!/usr/bin/env bash
# The scale benchmark (by hand, not in CI): deposition packings of N grains (hyperstat generate),
# then each stage of `analyze` on its own, with its wall time and peak memory (GNU time) and a
# time limit per stage. Writes DIR/scale.csv and prints a Markdown table.
#   bash benches/scale.sh [DIR] [SIZES] [LIMIT_S]      (defaults: out/scale "10000 100000 1000000" 900)
# Stages: contacts+faces+Euler (--no-theorems); exact theorems (the default: rank of A3, the
# augmented k x k rank mod p, the drop relation, single loops); minimum cycle basis (--loops mcb,
# Horton, up to MCB_MAX grains; mcb-local: --mcb-method local at every size, and where both ran,
# whether their length histograms agree); forces (--forces: the tangential and normal solves, no cone);
# theorems-2t (the theorems with --threads 2); end-to-end (--loops both --mcb-method local
# --forces, one core). inner_ms: the report's own time of the augmented rank (theorems) or of
# the basis (mcb); relation_ms: the report's time of the drop relation (theorems, end-to-end).
set -uo pipefail
cd "$(dirname "$0")/.."
DIR=${1:-out/scale}
SIZES=${2:-"10000 100000 1000000"}
LIMIT=${3:-900}
# Horton's basis is dense (O(λk) bits: 2.8 GB at 10^5 grains, measured): not run above this.
MCB_MAX=${MCB_MAX:-100000}
mkdir -p "$DIR"
cargo build --profile dist --quiet
B=target/dist/hyperstat
echo "grains,stage,status,wall_s,peak_rss_mb,inner_ms,relation_ms" > "$DIR/scale.csv"
for n in $SIZES; do
  g="$DIR/g$n.json"
  /usr/bin/time -f "%e %M" -o "$DIR/t.txt" $B generate --grains "$n" --out "$g" > /dev/null
  read -r wall rss < "$DIR/t.txt"
  echo "$n,generate,ok,$wall,$((rss / 1024)),," >> "$DIR/scale.csv"
  for stage in faces theorems theorems-2t mcb mcb-local forces end-to-end; do
    case $stage in
      faces) args=(--no-theorems) ;;
      theorems) args=() ;;
      mcb) args=(--loops mcb --no-theorems) ;;
      mcb-local) args=(--loops mcb --mcb-method local --no-theorems) ;;
      forces) args=(--forces --no-theorems) ;;
      theorems-2t) args=(--threads 2) ;;
      end-to-end) args=(--loops both --mcb-method local --forces) ;;
    esac
    if [ "$stage" = mcb ] && [ "$n" -gt "$MCB_MAX" ]; then
      echo "$n,mcb,not run (above MCB_MAX=$MCB_MAX),,,," >> "$DIR/scale.csv"
      rm -f "$DIR/r-$n-mcb.json"
      continue
    fi
    r="$DIR/r-$n-$stage.json"
    rm -f "$r"
    /usr/bin/time -f "%e %M" -o "$DIR/t.txt" timeout "$LIMIT" $B analyze "$g" "${args[@]}" --json "$r" -q > /dev/null 2> "$DIR/err.txt"
    code=$?
    read -r wall rss < <(tail -1 "$DIR/t.txt")
    status=ok
    [ $code -eq 124 ] && status="time limit ${LIMIT} s"
    [ $code -ne 0 ] && [ $code -ne 124 ] && status="failed ($code: $(head -c 120 "$DIR/err.txt" | tr ',\n' ';  '))"
    inner=""
    relation=""
    if [ -s "$r" ]; then
      read -r inner relation < <(python3 -c "
import json, sys
d = json.load(open('$r'))
s = '$stage'
t = (d.get('theorems') or {}).get('time_ms', {})
inner = round(t['augmented_rank']) if s.startswith('theorems') else round(sum(d['mcb']['time_ms'].values())) if s.startswith('mcb') else '-'
print(inner, round(t['relation']) if 'relation' in t else '-')")
      [ "$inner" = - ] && inner=""
      [ "$relation" = - ] && relation=""
    fi
    if [ "$stage" = mcb-local ] && [ -s "$DIR/r-$n-mcb.json" ] && [ -s "$r" ]; then
      status="$status; $(python3 -c "
import json
a = json.load(open('$DIR/r-$n-mcb.json'))['mcb']['stats']['histogram']
b = json.load(open('$r'))['mcb']['stats']['histogram']
print('same lengths as Horton' if a == b else 'LENGTHS DIFFER FROM HORTON')")"
    fi
    echo "$n,$stage,$status,$wall,$((rss / 1024)),$inner,$relation" >> "$DIR/scale.csv"
    echo "$n $stage: $status, $wall s, $((rss / 1024)) MB" >&2
  done
done
python3 - "$DIR/scale.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
print("| grains | stage | status | wall (s) | peak RSS (MB) | inner (ms) | relation (ms) |")
print("|---|---|---|---|---|---|---|")
for r in rows:
    print(f"| {r['grains']} | {r['stage']} | {r['status']} | {r['wall_s']} | {r['peak_rss_mb']} | {r['inner_ms']} | {r['relation_ms']} |")
PY
