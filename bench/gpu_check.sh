#!/usr/bin/env bash
# The GPU check for a lent device machine (issue 25; docs/gpu_check.md).
# The device machine has no network and runs one command of at most 10 minutes in a copy of the
# working tree plus the carried paths, so everything it needs is built and collected here first.
#
#   bench/gpu_check.sh prepare [--jobs N] [--no-build]
#       (here) builds the GCC `offload` preset (nvptx: cakeflow, the unit tests, bench_dem,
#       bench_coupled, gpu_probe) and the host `release` benchmarks, and collects into
#       build/gpu_bundle/ what the device machine runs: payload.tar.xz (the stripped binaries at
#       their build paths, the shared libraries they need apart from glibc, with libgomp's nvptx
#       plugin and the libgomp it belongs to, and the cached settled bed of bench_dem if there is
#       one), MANIFEST.sha256 (every file) and info.txt. Installs nothing: names the Debian
#       packages that are missing and stops (exit 2). Ends with `check`.
#   bench/gpu_check.sh check
#       (here or there) the bundle is complete: the sha256 of every file, every binary's shared
#       libraries resolved by ldd inside the bundle or glibc (nothing "not found", nothing from
#       elsewhere), and its size under GPU_CHECK_MAX_MIB (default 40; the device call carries
#       64 MiB with the working tree). Exit 0, or 1 with the reasons.
#   bench/gpu_check.sh run [--dry-run] [--smoke] [--stages LIST] [--budget SECONDS]
#       (there) unpacks and checks the bundle, finds the GPU (nvidia-smi) and runs the stages, each
#       in its own time budget (scaled to --budget, default 540 s), a failed stage not stopping
#       the others:
#         probe    gpu_probe and `cakeflow info` with OMP_TARGET_OFFLOAD=MANDATORY
#         unit     every unit-test executable of the offload build, CAKEFLOW_DEVICE=gpu
#         compare  the determinism cases on the host path and twice on the device path
#                  (checkpoint.h5, result.h5, summary.json compared field by field)
#         bench    bench_dem and bench_coupled at 10^5, 10^6, 10^7 spheres on the device
#         kernels  time per kernel (Nsight Compute, ncu) over a bench_dem run at 10^6
#         scaling  bench/scaling.sh 1 .. nproc threads, host `release` build
#       then prints the table and a summary. Files go to $OUT (else build/gpu_check_out): at most
#       8, as the device tool returns them. --stages probe,bench runs those only. --dry-run stops
#       after finding the GPU and running the probe, printing the plan. --smoke runs only the bench
#       stage's parsing on the host build at tiny sizes (no GPU; a few seconds).
#       Exit 0: all stages passed; 1: a stage failed; 2: bad arguments or no bundle; 3: no GPU.
set -uo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bundle=${GPU_CHECK_BUNDLE:-$root/build/gpu_bundle}
max_mib=${GPU_CHECK_MAX_MIB:-40}
me=gpu_check.sh

# The glibc of the device machine is used, not bundled (it must be at least the version info.txt
# names); everything else a binary links is bundled.
glibc_re='^(linux-vdso\.so|ld-linux-x86-64\.so|libc\.so|libm\.so|libpthread\.so|libdl\.so|librt\.so|libresolv\.so|libutil\.so|libmvec\.so)'
packages=(g++-12 gcc-12-offload-nvptx libgomp-plugin-nvptx1 nvptx-tools cmake libhdf5-dev
          libbenchmark-dev libgtest-dev libeigen3-dev libcli11-dev libtoml11-dev nlohmann-json3-dev
          python3 xz-utils binutils)
off_bins=(cakeflow gpu_probe bench_dem bench_coupled)
rel_bins=(cakeflow bench_dem bench_coupled)

die() { echo "$me: $*" >&2; exit 2; }
py_for_json() { command -v python3 || echo /usr/bin/python3; }

# ---- prepare --------------------------------------------------------------------------------

missing_packages() {
  local p miss=()
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || miss+=("$p")
  done
  echo "${miss[*]}"
}

build_all() {
  local jobs=$1
  [ -f "$root/build/offload/CMakeCache.txt" ] || (cd "$root" && cmake --preset offload) || return 1
  cmake --build "$root/build/offload" --target unit_tests bench_dem bench_coupled gpu_probe -j"$jobs" ||
    return 1
  [ -f "$root/build/release/CMakeCache.txt" ] || (cd "$root" && cmake --preset release) || return 1
  cmake --build "$root/build/release" --target cakeflow bench_dem bench_coupled -j"$jobs"
}

# The shared libraries FILE needs (resolved paths), glibc's own left out.
needed_libs() {
  ldd "$1" 2>/dev/null | awk '$2 == "=>" && $3 ~ /^\// {print $1, $3}' |
    while read -r name path; do [[ $name =~ $glibc_re ]] || echo "$path"; done
}

# The highest GLIBC_x.y symbol version FILE needs.
glibc_needed() {
  objdump -T "$1" 2>/dev/null | grep -o 'GLIBC_[0-9.]*' | sort -t. -k1,1 -k2,2n -u | tail -n 1
}

collect() {
  local stage=$1 f lib plugin
  rm -rf "$stage" && mkdir -p "$stage/tree/build/offload/bin" "$stage/tree/build/release/bin" "$stage/lib"
  for f in "${off_bins[@]}"; do
    [ -x "$root/build/offload/bin/$f" ] || { echo "$me: build/offload/bin/$f missing" >&2; return 1; }
    cp "$root/build/offload/bin/$f" "$stage/tree/build/offload/bin/"
  done
  for f in "$root"/build/offload/bin/test_*; do
    [ -x "$f" ] && cp "$f" "$stage/tree/build/offload/bin/"
  done
  for f in "${rel_bins[@]}"; do
    [ -x "$root/build/release/bin/$f" ] || { echo "$me: build/release/bin/$f missing" >&2; return 1; }
    cp "$root/build/release/bin/$f" "$stage/tree/build/release/bin/"
  done
  # bench_dem's settled bed, if this tree has poured it (else the device run pours it).
  f=$root/build/release/bench_data/bed/checkpoint.h5
  if [ -f "$f" ]; then
    mkdir -p "$stage/tree/build/release/bench_data/bed"
    cp "$f" "$stage/tree/build/release/bench_data/bed/"
  fi
  plugin=$(ldconfig -p | awk '/libgomp-plugin-nvptx\.so\.1 / {print $NF; exit}')
  [ -n "$plugin" ] || plugin=/usr/lib/x86_64-linux-gnu/libgomp-plugin-nvptx.so.1
  [ -f "$plugin" ] || { echo "$me: libgomp's nvptx plugin not found (libgomp-plugin-nvptx1)" >&2; return 1; }
  { for f in "$stage"/tree/build/*/bin/*; do needed_libs "$f"; done; echo "$plugin"; needed_libs "$plugin"; } |
    sort -u | while read -r lib; do
      cp -L "$lib" "$stage/lib/$(basename "$lib")"
    done
  strip --strip-unneeded "$stage"/tree/build/*/bin/* "$stage"/lib/* 2>/dev/null
  chmod u+w "$stage"/lib/*
}

write_info() {
  local stage=$1 f g need=GLIBC_2.2.5
  for f in "$stage"/tree/build/*/bin/* "$stage"/lib/*; do
    g=$(glibc_needed "$f")
    [ -n "$g" ] && need=$(printf '%s\n%s\n' "$need" "$g" | sort -t. -k1,1 -k2,2n | tail -n 1)
  done
  {
    echo "source_dir=$root"
    echo "commit=$(git -C "$root" rev-parse HEAD 2>/dev/null)$(git -C "$root" diff --quiet 2>/dev/null || echo +changes)"
    echo "prepared_utc=$(date -u +%Y-%m-%dT%H:%M:%SZ)"
    echo "compiler=$(g++-12 --version | head -n 1)"
    echo "glibc_needed=${need#GLIBC_}"
    echo "libgomp=$(dpkg-query -W -f='${Version}' libgomp1 2>/dev/null) plugin=$(dpkg-query -W -f='${Version}' libgomp-plugin-nvptx1 2>/dev/null)"
  } > "$stage/info.txt"
}

pack() {
  local stage=$1 out=$2
  (cd "$stage" && find tree lib -type f | LC_ALL=C sort | xargs sha256sum) > "$out/MANIFEST.sha256"
  # One xz stream (-9: a 64 MiB dictionary, many executables long): the test executables share most of
  # their code, so each after the first costs little.
  (cd "$stage" && tar -cf - --sort=name --owner=0 --group=0 tree lib) |
    xz -9 -T1 > "$out/payload.tar.xz" || return 1
  (cd "$out" && sha256sum payload.tar.xz) >> "$out/MANIFEST.sha256"
  cp "$stage/info.txt" "$out/"
}

prepare() {
  local jobs=2 build=1 miss
  while [ $# -gt 0 ]; do
    case $1 in
      --jobs) [ $# -ge 2 ] && [[ $2 =~ ^[1-9][0-9]*$ ]] || die "prepare: --jobs needs a whole number"; jobs=$2; shift 2 ;;
      --no-build) build=0; shift ;;
      *) die "prepare: unknown argument '$1' (prepare [--jobs N] [--no-build])" ;;
    esac
  done
  miss=$(missing_packages)
  [ -z "$miss" ] || die "prepare: missing Debian packages: $miss (apt-get install $miss, or ./setup --offload)"
  if [ "$build" = 1 ]; then
    build_all "$jobs" || { echo "$me: prepare: the build failed" >&2; exit 1; }
  fi
  local stage=$bundle.stage new=$bundle.new
  rm -rf "$new" && mkdir -p "$new"
  collect "$stage" || exit 1
  write_info "$stage"
  pack "$stage" "$new" || { echo "$me: prepare: packing failed" >&2; exit 1; }
  rm -rf "$stage" "$bundle" && mv "$new" "$bundle"
  echo "$me: bundle $bundle: $(du -sk "$bundle" | awk '{printf "%.1f MiB", $1 / 1024}')" \
       "($(wc -l < "$bundle/MANIFEST.sha256") files in the manifest)"
  check
}

# ---- check ----------------------------------------------------------------------------------

# Unpacks the payload into DIR (tree/ and lib/) and checks every file against the manifest.
unpack() {
  local dir=$1
  [ -f "$bundle/payload.tar.xz" ] && [ -f "$bundle/MANIFEST.sha256" ] ||
    { echo "$me: no bundle in $bundle (run bench/gpu_check.sh prepare here first)" >&2; return 2; }
  (cd "$bundle" && grep ' payload.tar.xz$' MANIFEST.sha256 | sha256sum --quiet -c - > /dev/null 2>&1) ||
    { echo "$me: $bundle/payload.tar.xz does not match MANIFEST.sha256" >&2; return 1; }
  rm -rf "$dir" && mkdir -p "$dir"
  if command -v xz > /dev/null; then
    xz -dc "$bundle/payload.tar.xz" | tar -xf - -C "$dir" || return 1
  else  # the device image may lack xz; python3's tarfile reads it
    "$(py_for_json)" -c 'import sys, tarfile; tarfile.open(sys.argv[1]).extractall(sys.argv[2])' \
      "$bundle/payload.tar.xz" "$dir" || return 1
  fi
  (cd "$dir" && grep -v ' payload.tar.xz$' "$bundle/MANIFEST.sha256" | sha256sum --quiet -c - 2>&1 | head -n 5 >&2; exit "${PIPESTATUS[1]}") ||
    { echo "$me: the unpacked files do not match MANIFEST.sha256" >&2; return 1; }
}

# Every binary and library in DIR resolves its libraries inside DIR/lib or to glibc.
check_ldd() {
  local dir=$1 f bad=0 out
  for f in "$dir"/tree/build/*/bin/* "$dir"/lib/*; do
    out=$(LD_LIBRARY_PATH=$dir/lib ldd "$f" 2>&1)
    if grep -q 'not found' <<< "$out"; then
      echo "$me: check: $(basename "$f"): $(grep 'not found' <<< "$out" | awk '{print $1}' | tr '\n' ' ')not found" >&2
      bad=1
    fi
    awk -v d="$dir/lib/" -v re="$glibc_re" '$2 == "=>" && $3 ~ /^\// && index($3, d) != 1 && $1 !~ re {print $1, $3}' <<< "$out" |
      while read -r name path; do
        echo "$me: check: $(basename "$f"): $name resolves outside the bundle ($path)" >&2
        echo x
      done | grep -q x && bad=1
  done
  return $bad
}

check() {
  local dir=$bundle.check bad=0 kib rc=0
  unpack "$dir" || rc=$?
  [ $rc = 0 ] || { rm -rf "$dir"; return $rc; }
  [ -f "$dir/lib/libgomp-plugin-nvptx.so.1" ] || { echo "$me: check: libgomp-plugin-nvptx.so.1 missing" >&2; bad=1; }
  [ -f "$dir/lib/libgomp.so.1" ] || { echo "$me: check: libgomp.so.1 missing" >&2; bad=1; }
  for f in "${off_bins[@]}"; do [ -x "$dir/tree/build/offload/bin/$f" ] || { echo "$me: check: offload $f missing" >&2; bad=1; }; done
  for f in "${rel_bins[@]}"; do [ -x "$dir/tree/build/release/bin/$f" ] || { echo "$me: check: release $f missing" >&2; bad=1; }; done
  ls "$dir"/tree/build/offload/bin/test_* > /dev/null 2>&1 || { echo "$me: check: no unit-test executables" >&2; bad=1; }
  check_ldd "$dir" || bad=1
  kib=$(du -sk "$bundle" | awk '{print $1}')
  if [ "$kib" -gt $((max_mib * 1024)) ]; then
    echo "$me: check: the bundle is $((kib / 1024)) MiB, over GPU_CHECK_MAX_MIB=$max_mib" >&2
    bad=1
  fi
  echo "$me: check: $bundle: $(awk -v k="$kib" 'BEGIN {printf "%.1f", k / 1024}') MiB packed," \
       "$(du -sk "$dir" | awk '{printf "%.1f", $1 / 1024}') MiB unpacked," \
       "$(find "$dir"/tree/build/*/bin -type f | wc -l) binaries, $(ls "$dir/lib" | wc -l) libraries;" \
       "$(grep glibc_needed "$bundle/info.txt")"
  rm -rf "$dir"
  [ $bad = 0 ] && echo "$me: check: ok" || echo "$me: check: FAILED" >&2
  return $bad
}

# ---- run ------------------------------------------------------------------------------------
# shellcheck source=bench/gpu_check_run.sh
. "$root/bench/gpu_check_run.sh"

case ${1:-} in
  prepare) shift; prepare "$@" ;;
  check) shift; [ $# = 0 ] || die "check takes no arguments"; check ;;
  run) shift; run_main "$@" ;;
  *) die "usage: bench/gpu_check.sh prepare [--jobs N] [--no-build] | check | run [--dry-run] [--smoke] [--stages LIST] [--budget SECONDS]" ;;
esac
