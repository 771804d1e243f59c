#!/usr/bin/env bash
# Runs every libFuzzer target of a fuzz build for a bounded time, each on a
# scratch copy of its seed corpus (the committed seeds are never modified),
# and fails when any target reports a finding.
# With DATA_DIR (the shared real data), the scratch corpora also get a few
# slices of the real captures and CAN logs, read in place at run time: real
# bytes reach deeper paths than the hand-made seeds, and nothing is copied into
# the repository.
# usage: run-fuzzers.sh BUILD_DIR CORPUS_DIR SECONDS [DATA_DIR]
# Prints one line per target: executed units, executions per second, new
# corpus units and peak memory; findings land in BUILD_DIR/fuzz-findings/NAME/.
set -uo pipefail
build=${1:?build folder}; corpus=${2:?corpus folder}; seconds=${3:-60}; data=${4:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
touch "$work/started"  # artifacts newer than this are this run's findings

# bytes FILE OFFSET COUNT: COUNT bytes of FILE from byte OFFSET (0-based).
bytes() { tail -c +$(($2 + 1)) "$1" | head -c "$3"; }

# Real-data seeds. Offsets are those of the captures listed in the data's
# SOURCES.md: pcap records of 16 + 1248 bytes (42 bytes of Ethernet, IPv4 and
# UDP headers, then a 1206-byte data payload); the fifth HDL-32E record is a
# 512-byte position packet.
add_real_seeds() {
    local name=$1 dir=$2
    local hdl32="$data/velodyne/hdl32_example.pcap" vlp16="$data/velodyne/velodyne_example.pcap"
    case $name in
        velodyne_packet)
            # Byte 0 is the target's configuration byte: 0x00 strongest-return defaults,
            # 0x04 accepts other products (the VLP-16).
            if [[ -r $hdl32 ]]; then
                { printf '\x00'; for k in 0 1 2; do bytes "$hdl32" $((82 + k * 1264)) 1206; done; } \
                    > "$dir/real_hdl32_three_packets"
                { printf '\x00'; bytes "$hdl32" $((5080 + 58)) 512; } > "$dir/real_hdl32_position"
            fi
            if [[ -r $vlp16 ]]; then
                { printf '\x04'; for k in 0 1; do bytes "$vlp16" $((82 + k * 1264)) 1206; done; } \
                    > "$dir/real_vlp16_two_packets"
            fi
            ;;
        velodyne_pcap)
            # Whole records only: four data packets and one position packet.
            [[ -r $hdl32 ]] && head -c 5650 "$hdl32" > "$dir/real_hdl32_head.pcap"
            [[ -r $vlp16 ]] && head -c $((24 + 3 * 1264)) "$vlp16" > "$dir/real_vlp16_head.pcap"
            ;;
        candump_reader)
            local log
            for log in "$data"/bus/*; do
                [[ -r $log ]] && head -n 40 "$log" > "$dir/real_$(basename "$log")"
            done
            ;;
    esac
}

fuzz_stat() { grep -E "^stat::$2:" "$1" | awk '{print $2}' | tail -n 1; }

failed=0
found=0
for fuzzer in "$build"/tests/fuzz/*_fuzz; do
    [[ -x "$fuzzer" ]] || continue
    found=$((found + 1))
    name=$(basename "$fuzzer" _fuzz)
    log="$build/fuzz-findings/$name.log"
    mkdir -p "$work/$name" "$build/fuzz-findings/$name"
    cp -r "$corpus/$name/." "$work/$name/" 2>/dev/null || true
    [[ -n $data && -d $data ]] && add_real_seeds "$name" "$work/$name"
    seeds=$(find "$work/$name" -type f | wc -l)
    echo "fuzz: $name for ${seconds} s from $seeds seeds"
    if ! "$fuzzer" -max_total_time="$seconds" -print_final_stats=1 \
            -artifact_prefix="$build/fuzz-findings/$name/" "$work/$name" > "$log" 2>&1; then
        echo "fuzz: $name FOUND A PROBLEM, see $log and its artifacts:"
        find "$build/fuzz-findings/$name" -type f -newer "$work/started" | sed "s/^/fuzz:   /"
        failed=1
    else
        echo "fuzz: $name ok: $(fuzz_stat "$log" number_of_executed_units) units," \
             "$(fuzz_stat "$log" average_exec_per_sec) exec/s," \
             "$(fuzz_stat "$log" new_units_added) new units, peak $(fuzz_stat "$log" peak_rss_mb) MB"
    fi
done
if [[ $found -eq 0 ]]; then
    echo "fuzz: no fuzz targets in $build/tests/fuzz (configure with the fuzz preset)"
    exit 1
fi
exit $failed
