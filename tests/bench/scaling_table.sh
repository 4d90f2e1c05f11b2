#!/usr/bin/env bash
# bench/scaling.sh's table from a stand-in benchmark with known rates (exact arithmetic, so the
# printed percentages are checked to the digit). Three rounds; round r's 1-thread rate is
# 1.0, 0.5, 0.8 e6 (the machine's "minutes" differ), its 2-thread efficiency 90, 95, 75 %, and
# its second CPU runs 1 thread at 1, 1, 0.5 times the first's. Expected at 2 threads:
#   eff. (best with best)  1.8e6 / (2 x 1.0e6)             = 90 %
#   paired eff.            median(90, 95, 75) and range    = 90 % (75-95 %)
#   vs cores               median(1.8/2.0, 0.95/1.0, 1.2/1.2) = 95 %
# A second stand-in, BM_FakeBeds/1, reports bsp_eff 0.9, 0.8, 1.0 at 2 threads (1 at 1 thread):
#   bsp eff.               median and range                = 90 % ( 80-100 %)
# A third, BM_FakePaired/1, reports eff_paired 0.88, 0.92, 0.86 and eff_best 0.9, 0.95, 0.9 at
# 2 threads, and is left out of the rate table (its items/s mixes thread counts):
#   in-run eff.            median and range                = 88 % ( 86- 92 %)
#   in-run best            median and range                = 90 % ( 90- 95 %)
# --raw FILE lists every measurement (round 2 at 2 threads: 0.5e6 x 2 x 0.95 = 950000), and bad
# --rounds or a --raw file in a missing directory exits with 2. usage: scaling_table.sh SCALING_SH WORKDIR
set -eu
script=$1; work=$2
rm -rf "$work" && mkdir -p "$work"
if out=$("$script" --rounds 0 2>&1); then echo "FAIL: --rounds 0 accepted"; exit 1; fi
"$script" --rounds 0 >/dev/null 2>&1 || rc=$?
[ "${rc:-0}" = 2 ] || { echo "FAIL: --rounds 0 gave exit code ${rc:-0}, not 2"; exit 1; }
case $out in *--rounds*) ;; *) echo "FAIL: message does not name --rounds: $out"; exit 1 ;; esac
rc=0
out=$("$script" --raw "$work/no/such/dir/raw.txt" 2>&1) || rc=$?
[ "$rc" = 2 ] || { echo "FAIL: --raw into a missing directory gave exit code $rc, not 2"; exit 1; }
case $out in *"--raw $work/no/such/dir/raw.txt"*) ;; *) echo "FAIL: message does not name the --raw file: $out"; exit 1 ;; esac
if [ "$(env -u OMP_NUM_THREADS -u OMP_THREAD_LIMIT nproc)" -lt 2 ]; then echo "one CPU: only the bad-input check applies"; exit 0; fi

cat > "$work/fake_bench" <<FAKE
#!/usr/bin/env bash
# A pinned run (per-core) sees one CPU; the others count the rounds by their 1-thread runs.
state=$work/rounds
t=\${OMP_NUM_THREADS:-1}
cpu=\$(awk '/^Cpus_allowed_list/ {print \$2}' /proc/self/status)
pinned=0
[ "\$(env -u OMP_NUM_THREADS -u OMP_THREAD_LIMIT nproc)" = 1 ] && pinned=1
[ "\$pinned" = 0 ] && [ "\$t" = 1 ] && echo x >> "\$state"
r=\$(wc -l < "\$state")
first=\$(awk '/^Cpus_allowed_list/ {print \$2}' /proc/\$PPID/status | cut -d, -f1 | cut -d- -f1)
rate=\$(awk -v r="\$r" -v t="\$t" -v pinned="\$pinned" -v cpu="\$cpu" -v first="\$first" 'BEGIN {
  split("1.0 0.5 0.8", base, " "); split("0.90 0.95 0.75", eff, " "); split("1 1 0.5", second, " ")
  if (pinned) x = base[r] * (cpu == first ? 1 : second[r])
  else x = base[r] * t * (t == 1 ? 1 : eff[r])
  printf "%.6g", 1e6 * x }')
bsp=\$(awk -v r="\$r" -v t="\$t" 'BEGIN { split("0.9 0.8 1.0", b, " "); printf "%.6g", t == 1 ? 1 : b[r] }')
printf '{\n  "benchmarks": [\n    {\n      "name": "BM_Fake/1",\n      "items_per_second": %s,\n    },\n' "\$rate"
peff=\$(awk -v r="\$r" -v t="\$t" 'BEGIN { split("0.88 0.92 0.86", b, " "); printf "%.6g", t == 1 ? 1 : b[r] }')
printf '    {\n      "name": "BM_FakeBeds/1",\n      "bsp_eff": %s,\n      "items_per_second": %s,\n    },\n' "\$bsp" "\$rate"
pbest=\$(awk -v r="\$r" -v t="\$t" 'BEGIN { split("0.9 0.95 0.9", b, " "); printf "%.6g", t == 1 ? 1 : b[r] }')
printf '    {\n      "name": "BM_FakePaired/1",\n      "eff_best": %s,\n      "eff_paired": %s,\n      "items_per_second": %s,\n    }\n  ]\n}\n' "\$pbest" "\$peff" "\$rate"
FAKE
chmod +x "$work/fake_bench"
table=$("$script" "$work/fake_bench" --rounds 3 --per-core --raw "$work/raw.txt" 2>/dev/null)
echo "$table"
row=$(echo "$table" | awk '$1 == "BM_Fake/1" && $2 == 2')
set -- $row
# name threads best speedup eff median paired (lo- hi%) vs-cores
[ "$3" = 1.8e+06 ] || { echo "FAIL: best rate $3, expected 1.8e+06"; exit 1; }
[ "$5" = 90% ] || { echo "FAIL: best-with-best efficiency $5, expected 90%"; exit 1; }
[ "$6" = 1.2e+06 ] || { echo "FAIL: median rate $6, expected 1.2e+06"; exit 1; }
[ "$7" = 90% ] || { echo "FAIL: paired efficiency $7, expected 90%"; exit 1; }
case "$row" in *"( 75- 95%)"*) ;; *) echo "FAIL: paired range in '$row', expected ( 75- 95%)"; exit 1 ;; esac
[ "${!#}" = 95% ] || { echo "FAIL: vs cores ${!#}, expected 95%"; exit 1; }
bsp_row=$(echo "$table" | awk '$1 == "BM_FakeBeds/1" && $2 == 2 && /\(.*-.*\)$/ && NF == 5')
case "$bsp_row" in *" 90% ( 80-100%)") ;; *) echo "FAIL: bsp row '$bsp_row', expected 90% ( 80-100%)"; exit 1 ;; esac
peff_rows=$(echo "$table" | awk '$1 == "BM_FakePaired/1" && $2 == 2')
expected=$(printf '%-40s %7d %7d%% (%s)\n%-40s %7d %7d%% (%s)' BM_FakePaired/1 2 88 " 86- 92%" BM_FakePaired/1 2 90 " 90- 95%")
[ "$peff_rows" = "$expected" ] || { echo "FAIL: BM_FakePaired rows:"; echo "$peff_rows"; echo "expected (in-run eff., in-run best, and no rate row):"; echo "$expected"; exit 1; }
# The raw list: 3 rounds x (1, 2 threads, 2 pinned runs) x 3 benchmarks, and a header line.
[ "$(grep -vc '^#' "$work/raw.txt")" = 36 ] || { echo "FAIL: raw list has $(grep -vc '^#' "$work/raw.txt") lines, expected 36"; exit 1; }
grep -Eq '^BM_Fake/1 2 2 [0-9]{2}:[0-9]{2}:[0-9]{2} 950000 -$' "$work/raw.txt" ||
  { echo "FAIL: raw list lacks round 2 at 2 threads (950000):"; cat "$work/raw.txt"; exit 1; }
grep -Eq '^BM_Fake/1 3 c1 [0-9:]{8} 400000 -$' "$work/raw.txt" ||
  { echo "FAIL: raw list lacks round 3 on the second CPU (400000):"; cat "$work/raw.txt"; exit 1; }
grep -Eq '^BM_FakePaired/1 3 2 [0-9:]{8} 1.2e\+06 0.86$' "$work/raw.txt" ||
  { echo "FAIL: raw list lacks BM_FakePaired's eff_paired in round 3 (0.86):"; cat "$work/raw.txt"; exit 1; }
echo "scaling table as expected"
