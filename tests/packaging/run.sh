#!/bin/sh
# run.sh MODE SOURCE WORK: builds and runs the consumer project with endocast used by MODE
# (add_subdirectory, find_package, fetchcontent, single_header) in the folder WORK.
set -eu
mode=$1; source=$2; work=$3
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work"; mkdir -p "$work"
case "$mode" in
  find_package)
    cmake -S "$source" -B "$work/endocast-build" -DENDOCAST_BUILD_TESTS=OFF -DENDOCAST_BUILD_DEMO=OFF \
          -DENDOCAST_BUILD_BENCHMARKS=OFF > "$work/log" 2>&1
    cmake --build "$work/endocast-build" >> "$work/log" 2>&1  # the GL loader (endocast::gl) is a library
    cmake --install "$work/endocast-build" --prefix "$work/prefix" >> "$work/log" 2>&1
    cmake -S "$here/consumer" -B "$work/build" -DMODE=find_package -DCMAKE_PREFIX_PATH="$work/prefix" >> "$work/log" 2>&1
    test -f "$work/prefix/share/pkgconfig/endocast.pc"
    PKG_CONFIG_PATH="$work/prefix/share/pkgconfig" pkg-config --cflags endocast | grep -q -- "share/pkgconfig/../../include" ;;
  add_subdirectory|fetchcontent)
    cmake -S "$here/consumer" -B "$work/build" -DMODE="$mode" -DENDOCAST_SOURCE="$source" > "$work/log" 2>&1 ;;
  single_header)
    # the single header alone, with a bare compiler command line
    ${CXX:-c++} -std=c++17 -O1 -DENDOCAST_WITH_ZLIB=1 -DENDOCAST_CONSUMER_SINGLE_HEADER -I "$source/single_include" \
      "$here/consumer/consumer.cpp" -o "$work/consumer" -lz -pthread > "$work/log" 2>&1 || { cat "$work/log"; exit 1; }
    "$work/consumer"; exit $? ;;
  *) echo "run.sh: unknown mode $mode" >&2; exit 2 ;;
esac
cmake --build "$work/build" >> "$work/log" 2>&1 || { tail -30 "$work/log"; exit 1; }
if [ -x "$work/build/consumer_gl" ]; then "$work/build/consumer_gl"; fi
"$work/build/consumer"
