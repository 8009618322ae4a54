#!/usr/bin/env bash
# Builds the scene-parser fuzz target with clang (libFuzzer + ASan + UBSan) into build-fuzz/ and runs it for
# a bounded time: scripts/fuzz.sh [SECONDS] (default 600). Needs clang and libclang-rt (Debian: clang).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-600}"
if ! command -v clang++ >/dev/null; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get install -y -q --no-install-recommends clang libclang-rt-dev
fi
scripts/setup.sh
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ -DSWIRL_FUZZ=ON \
      -DSWIRL_SANITIZE=address,undefined -DSWIRL_NATIVE=OFF >/dev/null
cmake --build build-fuzz -j "$(nproc)" --target scene_fuzz swirl
corpus=build-fuzz/fuzz-corpus findings=build-fuzz/fuzz-findings
mkdir -p "$corpus" "$findings"
cp -n assets/scenes/*.json assets/scenes/bench/*.json tests/data/bad/*.json tests/stress/*.json "$corpus"/ 2>/dev/null || true
[ -d tests/fuzz/regressions ] && cp -n tests/fuzz/regressions/* "$corpus"/ 2>/dev/null || true
# A dictionary of every scene key and common JSON tokens, so mutations reach deep into the schema.
dict=build-fuzz/scene.dict
{
  build-fuzz/swirl params 2>/dev/null | awk '{print $1}' | sed -E 's/.*\.//; s/\[\]//' | sort -u | sed 's/.*/"&"/' || true
  printf '"true"\n"false"\n"null"\n"{"\n"}"\n"["\n"]"\n":"\n","\n"1e308"\n"-1"\n"0"\n"1e-300"\n'
} > "$dict"
echo "fuzz: running scene_fuzz for ${seconds} s on $(nproc) core(s); corpus $corpus, findings $findings"
ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
  build-fuzz/tests/scene_fuzz "$corpus" -dict="$dict" -max_total_time="$seconds" -max_len=16384 -rss_limit_mb=4096 \
  -timeout=20 -artifact_prefix="$findings/" -print_final_stats=1
