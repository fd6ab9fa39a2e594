#!/usr/bin/env bash
# Fuzzes one of the project's parsers with libFuzzer (clang, AddressSanitizer + UBSan) for a
# bounded time and keeps what it finds: the corpus is merged (minimised) back into
# tests/fuzz/corpus/TARGET-CORPUS, which ctest replays. A crash leaves its input in the work
# directory and exits non-zero.
#   mcap   the MCAP reader (tests/fuzz/mcap_reader_fuzz.cc; corpus mcap; ctest mcap_fuzz_corpus)
#   drive  the drive protocol's decoders (tests/fuzz/drive_protocol_fuzz.cc; corpus
#          drive_protocol; ctest drive_protocol_fuzz_corpus)
# Usage: bash deploy/fuzz.sh mcap|drive [SECONDS]   (default 120)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
target="${1:-}"
seconds="${2:-120}"
eigen=$(pkg-config --cflags eigen3 2> /dev/null || echo -I/usr/include/eigen3)
case "$target" in
  mcap)
    name=mcap fuzz_src=tests/fuzz/mcap_reader_fuzz.cc seeds_src=tests/fuzz/make_seeds.cc
    sources=("$root"/common/mcap/{mcap_reader,crc32}.cc) seed_sources=("$root"/common/mcap/*.cc)
    max_len=4096 ;;
  drive)
    name=drive_protocol fuzz_src=tests/fuzz/drive_protocol_fuzz.cc
    seeds_src=tests/fuzz/make_drive_seeds.cc
    sources=("$root"/common/drive/drive_protocol.cc "$root"/common/mcap/crc32.cc)
    seed_sources=("${sources[@]}") max_len=512 ;;
  *) echo "usage: bash deploy/fuzz.sh mcap|drive [SECONDS]" >&2; exit 2 ;;
esac
command -v clang++ > /dev/null || {
  echo "fuzz: installing clang" >&2
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends clang > /dev/null
}
out=$(mktemp -d /tmp/stewart-fuzz.XXXXXX)
corpus="$root/tests/fuzz/corpus/$name"
mkdir -p "$corpus" "$out/new"
flags=(-std=c++20 -O1 -g -I"$root" $eigen -fsanitize=fuzzer,address,undefined
  -fno-sanitize-recover=all)
if [ -z "$(ls -A "$corpus")" ]; then
  clang++ -std=c++20 -O1 -I"$root" $eigen "$root/$seeds_src" "${seed_sources[@]}" -o "$out/make_seeds"
  "$out/make_seeds" "$corpus"
fi
clang++ "${flags[@]}" "$root/$fuzz_src" "${sources[@]}" -o "$out/fuzz"
echo "fuzz $target: ${seconds} s from $(ls "$corpus" | wc -l) corpus inputs (work dir $out)"
(cd "$out" && ./fuzz -max_total_time="$seconds" -max_len="$max_len" -timeout=10 \
  -print_final_stats=1 "$out/new" "$corpus" 2>&1 | tail -12)
# Merge what is new into the kept corpus, minimised.
(cd "$out" && ./fuzz -merge=1 -max_len="$max_len" "$corpus" "$out/new" 2>&1 | tail -2)
echo "fuzz $target: corpus now $(ls "$corpus" | wc -l) inputs in tests/fuzz/corpus/$name"
