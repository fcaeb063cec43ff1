#!/bin/sh
# make.sh RECTCAL: renders scene.json with `rectcal render` and lays the
# frames out as a recording, 0001.jpg ... in playing order: each still
# view held for 4 frames (the same bytes: a perfectly still hand), each
# move one frame. Run from this directory:  sh make.sh ../../../build/rectcal
set -eu
rectcal=${1:-../../../build/rectcal}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$rectcal" render scene.json -o "$tmp" >/dev/null
rm -f [0-9][0-9][0-9][0-9].jpg
n=0
for step in a:4 move1:1 frontal:4 move2:1 b:4 move3:1 a_again:4 move4:1 c:4; do
    view=${step%%:*}
    hold=${step##*:}
    i=0
    while [ $i -lt "$hold" ]; do
        n=$((n + 1))
        cp "$tmp/$view.jpg" "$(printf '%04d.jpg' $n)"
        i=$((i + 1))
    done
done
cp "$tmp/truth.json" truth.json
echo "$n frames"
