#!/bin/bash
# crownshape forest: wall time by backend, alternated, 5 runs each (docs/BENCHMARKS.md).
# Prints one line per run: case, threads, backend, seconds (and for the files, per-tree seconds).
root="$(cd "$(dirname "$0")/.." && pwd)"
B="$root/target/release/crownshape"; D="${CROWNSHAPE_DATA:-$root/../shared/data}"
for t in 2 1; do
for i in 1 2 3 4 5; do for b in cgal rust; do rm -rf "${TMPDIR:-/tmp}/crownshape-forest-bench"; s=$(date +%s.%N); $B forest $D/lidr_mixedconifer_als_plot.laz -o "${TMPDIR:-/tmp}/crownshape-forest-bench" -q --backend $b --threads $t; e=$(date +%s.%N); echo "plot threads$t $b $(echo "$e - $s" | bc)"; done; done
done
for i in 1 2 3 4 5; do for b in cgal rust; do rm -rf "${TMPDIR:-/tmp}/crownshape-forest-bench"; s=$(date +%s.%N); $B forest $D/rtwig_coffeetree_leafoff.txt $D/adtree_lille_2.xyz $D/rtls_pc_tree_leafon.txt $D/ams_ahn_121913_487434.las $D/archi_tree1_leafoff.las $D/voxr_treecloud2013_sapling.xyz -o "${TMPDIR:-/tmp}/crownshape-forest-bench" -q --backend $b --threads 1; e=$(date +%s.%N); echo "files threads1 $b $(echo "$e - $s" | bc) $(tail -n +2 "${TMPDIR:-/tmp}/crownshape-forest-bench"/crowns.csv | cut -d, -f1,4,24 | tr '\n' ' ')"; done; done
