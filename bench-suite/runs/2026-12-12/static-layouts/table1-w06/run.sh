# Table I's eight agents on layout w06 (20 seeds each), from this folder's parent
cd "$(dirname "$0")/.."
for a in replay-ah replay-ah-l2 replay replay-l2 prop prop-l2 prop-ah best; do
  bench-suite run --agent $a --world w06/layout-06.png --testset set-w06.json --out table1-w06/$a -q | grep "^| w06" | sed "s/^/$a /"
done
