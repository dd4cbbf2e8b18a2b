#!/usr/bin/env bash
# Copy what a `nav-core reproduce` folder lets through its own .gitignore (stage markers,
# exported policies, CSV logs, results, figures, one recording per algorithm; no checkpoints,
# replay buffers or TensorBoard logs) into a folder inside the repository, to be committed.
# Training runs that no stage marker names (still training) are left out: without their
# checkpoint a fresh checkout starts them over anyway. A fresh checkout then continues the
# run with `nav-core reproduce ... --out DST`.
#
#   bash tools/publish_run.sh out/paper docs/results/paper/run
set -euo pipefail
if [ $# -ne 2 ]; then
    echo "usage: $0 RUN_FOLDER DESTINATION" >&2
    exit 2
fi
src=$1 dst=$2
if [ ! -f "$src/reproduce.json" ] || [ ! -f "$src/.gitignore" ]; then
    echo "$src is not a nav-core reproduce folder (no reproduce.json and .gitignore)" >&2
    exit 2
fi
# A throwaway git dir lists the files of $src that $src/.gitignore does not exclude.
index=$(mktemp -d)
trap 'rm -rf "$index"' EXIT
git init -q "$index"
mkdir -p "$dst"
dst=$(cd "$dst" && pwd)
cd "$src"
unfinished=()
for run in train/*/; do
    [ -d "$run" ] || continue
    name=$(basename "$run")
    grep -qs "$name" stages/*.json || unfinished+=(-e "^train/$name/")
done
git --git-dir="$index/.git" --work-tree=. ls-files --others --exclude-standard \
    | { if [ ${#unfinished[@]} -gt 0 ]; then grep -v "${unfinished[@]}"; else cat; fi; } \
    | tr '\n' '\0' | xargs -0 -r cp -p --parents -t "$dst"
du -sh "$dst"
