#!/bin/sh
# temporaries_refused.sh CXX INCLUDE_DIR GLM_INCLUDE: case 0 compiles, cases 1-6 fail on a deleted
# constructor (not on anything else).
set -u
cxx=$1; inc=$2; glm=$3
src=$(dirname "$0")/temporary_volume.cpp
out=$(mktemp)
if ! "$cxx" -std=c++17 -fsyntax-only -I"$inc" -I"$glm" -DENDOCAST_CASE=0 "$src" >"$out" 2>&1; then
  cat "$out"; echo "case 0 (a volume that lives) does not compile"; exit 1
fi
for case in 1 2 3 4 5 6; do
  if "$cxx" -std=c++17 -fsyntax-only -I"$inc" -I"$glm" -DENDOCAST_CASE=$case "$src" >"$out" 2>&1; then
    echo "case $case compiles: a temporary volume is accepted"; exit 1
  fi
  if ! grep -Eq "deleted (function|constructor)|use of deleted|call to deleted" "$out"; then
    cat "$out"; echo "case $case fails for another reason than the deleted constructor"; exit 1
  fi
done
rm -f "$out"
echo "ok: every view-keeping class refuses a temporary volume"
