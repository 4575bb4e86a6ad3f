#!/bin/sh
# The GP baseline of docs/gp-baseline.md: 10 seeds of scenario 1, 5 of scenario 2 (8000 generations,
# deterministic), two processes at a time, niced.  Then: python bench/gp_baseline.py runs/baseline
set -e
OUT=${1:-runs/baseline}
mkdir -p "$OUT"
{
  for s in 0 1 2 3 4 5 6 7 8 9; do echo "1 $s"; done
  for s in 0 1 2 3 4; do echo "2 $s"; done
} | xargs -P 2 -L 1 sh -c 'nice -n 10 env PYTHONPATH=src python -m llmgpbt evolve --method paper --scenario $0 --seed $1 \
      --generations 8000 --out '"$OUT"'/s$0-seed$1 --checkpoint-every 0 --quiet --json > '"$OUT"'/s$0-seed$1.json'
