#!/bin/sh
# Copy the experiment reports (Markdown, figures, summary and curve CSVs) from an
# experiment output folder into docs/results/, without the per-run folders.
#   sh bench/publish_results.sh results-out docs/results
set -eu
src=${1:-results-out}
dst=${2:-docs/results}
for variant in "$src"/*/; do
    v=$(basename "$variant")
    [ "$v" = runs ] && continue
    for exp in "$variant"*/; do
        [ -f "$exp/report.md" ] || continue
        e=$(basename "$exp")
        mkdir -p "$dst/$v/$e"
        cp "$exp"/report.md "$exp"/*.png "$exp"/summary.csv "$exp"/curves.csv "$dst/$v/$e/"
    done
done
echo "published to $dst"
