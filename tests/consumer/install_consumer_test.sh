#!/usr/bin/env bash
# install_consumer: swingspin as an installed package, used by a program
# outside its build.
#  1. `cmake --install BUILD --prefix STAGE` (a staging prefix in the build
#     tree).
#  2. The consumer project (this folder) configured by its own cmake run
#     with CMAKE_PREFIX_PATH=STAGE (find_package(swingspin), swingspin::rig),
#     built and run: it opens a simulated rig session on the installed
#     gimbal_yxy.toml and moves to ISB plane 30, elevation 60, axial 0 deg;
#     its printed pose must be within 1 deg of that target in each angle.
#  3. The same main.cpp compiled and linked with `pkg-config swingspin`
#     (STAGE/lib/pkgconfig) and run: the same check.
#  4. The installed `swingspin` program finds the installed rig file and,
#     when the images were built, the installed firmware (not the build
#     tree's).
#
# usage: install_consumer_test.sh CMAKE GENERATOR CXX LAUNCHER BUILD_DIR SOURCE_DIR EXTRA_FLAGS
set -euo pipefail

cmake_cmd=$1 generator=$2 cxx=$3 launcher=$4 build_dir=$5 consumer_src=$6 extra_flags=$7
work="$build_dir/install_consumer"
stage="$work/stage"
rm -rf "$work"
mkdir -p "$work"

fail() {
  echo "install_consumer: $*" >&2
  exit 1
}

target=(30 60 0)
# check_pose OUTPUT: the line "reached plane_deg P elevation_deg E axial_deg A"
# within 1 deg of the target in each angle.
check_pose() {
  local line
  line=$(grep '^reached ' <<<"$1") || fail "no 'reached' line in: $1"
  read -r _ _ plane _ elevation _ axial <<<"$line"
  awk -v p="$plane" -v e="$elevation" -v a="$axial" \
    -v tp="${target[0]}" -v te="${target[1]}" -v ta="${target[2]}" 'BEGIN {
      d = p - tp; if (d < 0) d = -d; if (d > 1) exit 1
      d = e - te; if (d < 0) d = -d; if (d > 1) exit 1
      d = a - ta; if (d < 0) d = -d; if (d > 1) exit 1
    }' || fail "reached plane $plane, elevation $elevation, axial $axial deg;" \
    "target ${target[*]} deg (1 deg allowed)"
  echo "  $line (target plane ${target[0]}, elevation ${target[1]}, axial ${target[2]})"
}

start_s=$(date +%s.%N)
echo "-- cmake --install $build_dir --prefix $stage"
"$cmake_cmd" --install "$build_dir" --prefix "$stage" >"$work/install.log" ||
  { cat "$work/install.log"; fail "cmake --install failed"; }
for f in bin/swingspin lib/cmake/swingspin/swingspinConfig.cmake lib/pkgconfig/swingspin.pc \
  share/swingspin/rigs/gimbal_yxy.toml include/swingspin/rig/session.hpp; do
  [[ -f "$stage/$f" ]] || fail "the install has no $f"
done

echo "-- the consumer project: find_package(swingspin)"
launcher_arg=()
[[ -n "$launcher" ]] && launcher_arg=(-DCMAKE_CXX_COMPILER_LAUNCHER="$launcher")
"$cmake_cmd" -S "$consumer_src" -B "$work/build" -G "$generator" \
  -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER="$cxx" "${launcher_arg[@]}" \
  -DCMAKE_PREFIX_PATH="$stage" -DCMAKE_CXX_FLAGS="$extra_flags" \
  -DCMAKE_EXE_LINKER_FLAGS="$extra_flags" >"$work/configure.log" ||
  { cat "$work/configure.log"; fail "configuring the consumer failed"; }
"$cmake_cmd" --build "$work/build" >"$work/build.log" ||
  { cat "$work/build.log"; fail "building the consumer failed"; }
out=$("$work/build/swingspin_consumer" "${target[@]}") || fail "the consumer failed: $out"
grep -qF "rig $stage/share/swingspin/rigs/gimbal_yxy.toml" <<<"$out" ||
  fail "the consumer did not use the installed rig file: $out"
check_pose "$out"

echo "-- the same program with pkg-config swingspin"
export PKG_CONFIG_PATH="$stage/lib/pkgconfig"
read -r -a pc_cflags <<<"$(pkg-config --cflags swingspin)" || fail "pkg-config --cflags swingspin"
read -r -a pc_libs <<<"$(pkg-config --libs swingspin)" || fail "pkg-config --libs swingspin"
read -r -a extra <<<"$extra_flags"
# shellcheck disable=SC2086 # the launcher may be empty
$launcher "$cxx" -std=c++20 -O2 "${extra[@]}" "${pc_cflags[@]}" \
  -DSWINGSPIN_CONSUMER_RIG="\"$stage/share/swingspin/rigs/gimbal_yxy.toml\"" \
  "$consumer_src/main.cpp" -o "$work/consumer_pc" "${pc_libs[@]}" ||
  fail "compiling the consumer with pkg-config's flags failed"
out=$("$work/consumer_pc" "${target[@]}") || fail "the pkg-config consumer failed: $out"
check_pose "$out"

echo "-- the installed program finds the installed data"
cd "$work"
out=$("$stage/bin/swingspin" sim --firmware --duration 0.2 --link-dir "$work/links" 2>&1) || true
grep -qF "($stage/share/swingspin/rigs/gimbal_yxy.toml)" <<<"$out" ||
  fail "the installed swingspin did not take the installed rig file: $out"
if [[ -f "$stage/share/swingspin/firmware/bridge_328p.elf" ]]; then
  grep -qF "$stage/share/swingspin/firmware/bridge_328p.elf" <<<"$out" ||
    fail "the installed swingspin did not take the installed firmware image: $out"
  echo "  firmware: $stage/share/swingspin/firmware/bridge_328p.elf"
else
  echo "  (no firmware images in this build: not checked)"
fi

awk -v s="$start_s" -v e="$(date +%s.%N)" 'BEGIN { printf "install_consumer: passed in %.1f s\n", e - s }'
