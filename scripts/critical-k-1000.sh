#!/usr/bin/env bash
# The first edition of the critical-k table of REPRODUCTION.md ("The critical k per world",
# docs/reproduction/critical-k-1000-scan.csv, from a binary that searched at every integer k): 1000 worlds per m,
# m = 2..7, both fields, as 64 shards run one after another at the lowest priority, so that
# it can go on beside other work and across sessions. A finished shard is skipped, a partial
# one resumes (--resume), and STATUS says how far it has come. Its rows have the first
# edition's nine columns, so running or merging them takes a binary from before the rows
# gained method, rises and windows (commit b1fbd00 or earlier). When all 64 are there:
#   navfield merge docs/reproduction/critical-k-1000/kstar-part-*.csv \
#       --out docs/reproduction/critical-k-1000-scan.csv --summary docs/reproduction/critical-k-1000-scan-summary.csv
set -uo pipefail
cd "$(dirname "$0")/.."
bin=${NAVFIELD_BIN:-target/release/navfield}
dir=docs/reproduction/critical-k-1000
mkdir -p "$dir"
for i in $(seq 0 63); do
    [ -f "$dir/kstar-part-$i.csv" ] && continue
    nice -n 19 "$bin" sweep --critical-k --m 2..7 --trials 1000 --fields navigation,corrected --seed 1 \
        --shard "$i/64" --resume --quiet --out "$dir/kstar-part-$i.csv" >/dev/null || {
        echo "error: shard $i failed" >&2
        exit 1
    }
    echo "$(ls "$dir"/kstar-part-*.csv | wc -l) of 64 shards done, $(date -u +%FT%TZ)" > "$dir/STATUS"
done
