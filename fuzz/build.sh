#!/bin/sh
# Builds the libFuzzer harness of the job intake (clang from Debian: apt-get install clang).
#   fuzz/build.sh [BUILD_DIR]         (default build-fuzz)
#   build-fuzz/job_fuzzer -max_total_time=600 -max_len=4096 build-fuzz/corpus fuzz/corpus
set -eu
src=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-"$src/build-fuzz"}
mkdir -p "$out"
${CXX:-clang++} -std=c++17 -O1 -g -fno-omit-frame-pointer \
  -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
  -I"$src" "$src/fuzz/job_fuzzer.cc" "$src/api/job_schema.cc" -o "$out/job_fuzzer"
echo "$out/job_fuzzer"
