#!/bin/sh
# exp4, beyond the paper: the refinement search against the paper's LLM-GP-BT and GP-BT, then the
# report (Markdown, log-axis figures, CSV) copied into docs/results/exp4/ without the per-run folders.
#   sh bench/exp4.sh                  # the full experiment: 10 runs per arm (seeds 0-9)
#   RUNS=3 sh bench/exp4.sh           # a reduced version: seeds 0-2
# Runs are kept in $OUT/runs (default results-out/runs, shared with exp1-3: the paper arms are their runs),
# so an interrupted experiment resumes where it stopped and finished runs are never redone.
set -eu
RUNS=${RUNS:-10}
WORKERS=${WORKERS:-1}
OUT=${OUT:-results-out}
R=${RESPONSES:-../shared/data/llm-responses/office-s\{scenario\}-\{prompt\}.json}
llmgpbt experiment exp4 --responses "$R" --runs "$RUNS" --workers "$WORKERS" --out "$OUT/exp4" --runs-dir "$OUT/runs"
mkdir -p docs/results/exp4
cp "$OUT"/exp4/exp4/report.md "$OUT"/exp4/exp4/*.png "$OUT"/exp4/exp4/*.csv docs/results/exp4/
echo "published to docs/results/exp4"
