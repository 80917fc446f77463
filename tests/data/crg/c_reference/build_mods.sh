#!/bin/sh
# Build dump_mods.c against the OpenCRG C baselib in /tmp/opencrg_c (extract.sh) and
# regenerate the committed references <name>.mods.txt (modifiers applied as
# c-api/demo/Simple does) for every sample in tests/data/crg/crg-txt and crg-mods and for
# roads/crg_example.crg, and
# for the binary samples in /tmp/opencrg_samples (their outputs stay in /tmp).
set -e
C=/tmp/opencrg_c
D=$(cd "$(dirname "$0")/.." && pwd)      # tests/data/crg
gcc -O2 -Wall -I$C/inc -o $C/dump_mods "$D/c_reference/dump_mods.c" $C/src/*.c -lm 2> $C/build_mods.log || { cat $C/build_mods.log; exit 1; }
mkdir -p $C/work /tmp/opencrg_samples/c_reference
# "../crg-txt/<file>" includes resolve from $C/work to $C/crg-txt (a copy of crg-txt).
cd $C/work
run() { # sample, output
  n=$(basename "$1" .crg)
  if $C/dump_mods "$1" "$2" > "$C/work/$n.mods.log" 2>&1; then st=ok; else st="exit $?"; fi
  sed -i -e "s|^# file: $D/\.\./\.\./\.\./|# file: |" -e "s|^# file: $D/|# file: tests/data/crg/|" "$2"
  echo "$n: $st, $(grep -c '^  u=' "$2") sample lines"
}
for f in "$D"/crg-txt/*.crg "$D"/crg-mods/*.crg "$D"/../../../roads/crg_example.crg; do run "$f" "$D/c_reference/$(basename "$f" .crg).mods.txt"; done
for f in /tmp/opencrg_samples/belgian_block*.crg; do run "$f" "/tmp/opencrg_samples/c_reference/$(basename "$f" .crg).mods.txt"; done
