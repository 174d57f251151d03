#!/usr/bin/env bash
# amrvr's two set-up commands on a fresh Debian 12 machine:
#   ./amrvr.sh demo   install what is missing, build Release into build/, generate the bubble
#                     sample, print its info and render it to demo.png
#   ./amrvr.sh test   same set-up, then the whole test suite (and the sanitizer build's unit tests);
#                     it fails first on a C++ file that clang-format would change
#   ./amrvr.sh format clang-format every C++ file in place (the repo's .clang-format)
#   ./amrvr.sh fuzz [SECONDS]   build the libFuzzer targets with clang and run them
# Idempotent: a second run with nothing changed only re-checks.
set -euo pipefail
cd "$(dirname "$0")"

PACKAGES=(cmake g++ pkg-config libvulkan-dev mesa-vulkan-drivers glslang-tools libglm-dev
  libglfw3-dev libzmq3-dev cppzmq-dev doctest-dev vulkan-validationlayers libpng-dev
  nlohmann-json3-dev libcli11-dev python3-yt xvfb libjpeg62-turbo-dev clang-format
  libhdf5-dev python3-h5py libboost-dev libssl-dev chromium chromium-driver python3-selenium)
FUZZ_PACKAGES=(clang libclang-rt-14-dev)
JOBS=${AMRVR_JOBS:-$(nproc)}

ensure_packages() {
  local missing=()
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  ((${#missing[@]} == 0)) && return 0
  if [[ $(id -u) -eq 0 ]]; then
    echo "amrvr.sh: installing ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  else
    echo "amrvr.sh: missing packages; run as root:"
    echo "  sudo apt-get install -y ${missing[*]}"
    exit 1
  fi
}

configure_and_build() { # dir, extra cmake args...
  local dir=$1
  shift
  if [[ ! -f $dir/CMakeCache.txt ]]; then
    cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
  fi
  cmake --build "$dir" -j "$JOBS"
}

# The C++ sources clang-format keeps: tracked files in a clone, every source otherwise.
cxx_sources() {
  if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
    git ls-files -- '*.cpp' '*.hpp' '*.h'
  else
    find engine apps cluster tests fuzz shaders/include \( -name '*.cpp' -o -name '*.hpp' -o -name '*.h' \) -type f
  fi
}

# Fails naming each C++ file that clang-format (Debian 12's, version 14) would change.
check_format() {
  local bad=()
  while IFS= read -r f; do
    clang-format --style=file "$f" | cmp -s - "$f" || bad+=("$f")
  done < <(cxx_sources)
  if ((${#bad[@]} > 0)); then
    echo "amrvr.sh: ${#bad[@]} file(s) not formatted as .clang-format says (./amrvr.sh format fixes them):"
    printf '  %s\n' "${bad[@]}"
    exit 1
  fi
}

# lavapipe: keep its threads to what the machine has, and give it a runtime dir.
export LP_NUM_THREADS=${LP_NUM_THREADS:-$(nproc)}
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp/amrvr-runtime-$(id -u)}
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"

cmd=${1:-demo}
case $cmd in
demo)
  ensure_packages "${PACKAGES[@]}"
  configure_and_build build
  sample=build/samples/bubble
  [[ -f $sample/Header ]] || ./build/amrvr gen --preset bubble --out "$sample"
  ./build/amrvr info "$sample"
  # The default renderer: the Vulkan slicer (lavapipe without a GPU; the CPU renderer, with a
  # warning, where there is no Vulkan device at all).
  ./build/amrvr render "$sample" --size 800x600 --out demo.png
  echo "amrvr.sh: wrote $(pwd)/demo.png"
  ;;
test)
  ensure_packages "${PACKAGES[@]}"
  start=$SECONDS
  check_format
  configure_and_build build
  built=$SECONDS
  # Memory errors fail CI, not users: every non-GPU test (unit, cluster) again under ASan and UBSan.
  # -O1 -g1: GCC compiles instrumented code at -O3 several times slower, and ASan's reports need
  # only line tables. That build runs at low priority beside the Release tests, which spend much
  # of their time waiting on child processes, sockets and heartbeats: it fills that idle CPU and
  # the tests keep theirs. Its own process group, so a failing test run stops it too.
  asan_log=build/sanitizer-build.log
  set -m
  (
    renice -n 10 "$BASHPID" >/dev/null
    configure_and_build build-asan -DAMRVR_SANITIZE=ON -DAMRVR_WITH_VULKAN=OFF \
      -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1"
  ) >"$asan_log" 2>&1 &
  asan_build=$!
  set +m
  trap 'kill -- "-$asan_build" 2>/dev/null || true' EXIT
  (cd build && ctest --output-on-failure -j "$JOBS")
  tested=$SECONDS
  if ! wait "$asan_build"; then
    cat "$asan_log"
    echo "amrvr.sh: the sanitizer build failed (log above, also in $asan_log)" >&2
    exit 1
  fi
  asan_built=$SECONDS
  (cd build-asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --output-on-failure -j "$JOBS")
  echo "amrvr.sh: format check and build $((built - start)) s, tests $((tested - built)) s," \
    "sanitizer build $((asan_built - tested)) s after them, its tests $((SECONDS - asan_built)) s;" \
    "$((SECONDS - start)) s in all"
  ;;
format)
  ensure_packages clang-format
  cxx_sources | xargs -d '\n' clang-format --style=file -i
  ;;
fuzz)
  ensure_packages "${PACKAGES[@]}" "${FUZZ_PACKAGES[@]}"
  if [[ ! -f build-fuzz/CMakeCache.txt ]]; then
    cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=Release -DAMRVR_FUZZ=ON -DAMRVR_WITH_VULKAN=OFF \
      -DAMRVR_BUILD_TESTS=OFF -DCMAKE_CXX_COMPILER=clang++ >/dev/null
  fi
  cmake --build build-fuzz -j "$JOBS" --target fuzz_header fuzz_cell_h fuzz_fab fuzz_protocol fuzz_remote_protocol \
    fuzz_enzo_hierarchy
  seconds=${2:-60}
  for f in build-fuzz/fuzz/fuzz_*; do
    name=$(basename "$f")
    mkdir -p "build-fuzz/corpus/$name"
    "$f" -max_total_time="$seconds" -print_final_stats=1 "build-fuzz/corpus/$name" fuzz/seeds/"${name#fuzz_}"
  done
  ;;
*)
  echo "usage: ./amrvr.sh demo|test|format|fuzz [SECONDS]" >&2
  exit 2
  ;;
esac
