#!/bin/sh
# Seeds for the blob fuzzer: the shipped examples exported by the tool in several
# formats, each prefixed with the harness's mode byte (1: the harness fixes the CRC,
# 0: the bytes as they are). Usage: make_seeds.sh MQRBF EXAMPLES_DIR CORPUS_DIR
set -eu
tool=$1
examples=$2
corpus=$3
rm -rf "$corpus"
mkdir -p "$corpus/seeds" "$corpus/work" "$corpus/plans"
plans=$corpus/plans
"$tool" plan "$examples/puma560.yaml" --as-given -o "$plans/puma.json"
"$tool" plan "$examples/puma560.yaml" --as-given --form paper -o "$plans/paper.json"
"$tool" plan "$examples/single_link.yaml" --as-given -o "$plans/link.json"
"$tool" plan "$examples/single_link.yaml" --as-given --kernel ga --form hermite -o "$plans/link-ga.json"
for scalar in double float q10.21 q31.32; do
  "$tool" export "$plans/puma.json" --scalar "$scalar" -o "$plans/puma-$scalar.mqt" >/dev/null
done
"$tool" export "$plans/paper.json" --scalar double -o "$plans/paper-double.mqt" >/dev/null
"$tool" export "$plans/link.json" --scalar double -o "$plans/link-double.mqt" >/dev/null
"$tool" export "$plans/link-ga.json" --scalar double -o "$plans/link-ga-double.mqt" >/dev/null
for blob in "$plans"/*.mqt; do
  name=$(basename "$blob" .mqt)
  { printf '\001'; cat "$blob"; } >"$corpus/seeds/$name"
  { printf '\000'; cat "$blob"; } >"$corpus/seeds/$name-raw"
done
echo "fuzz seeds: $(ls "$corpus/seeds" | wc -l) blobs in $corpus/seeds"
