#!/usr/bin/env bash
# The two commands of the README, with all set-up included:
#   ./run.sh demo   install what is missing, build, run a simulated scan of the paper's
#                   phantom and write its stiffness map to build/demo/
#   ./run.sh test   install what is missing, build, run every test suite
# Also: ./run.sh bench (print the benchmark figures), ./run.sh build.
set -euo pipefail
cd "$(dirname "$0")"
here=$(pwd)
jobs=${PALP_JOBS:-2}

packages=(cmake ninja-build g++ clang libclang-rt-14-dev clang-format clang-tidy ccache pkg-config
  libeigen3-dev libboost-dev libsqlite3-dev libsqlitecpp-dev libpq-dev postgresql-15
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev
  libcli11-dev libtomlplusplus-dev nlohmann-json3-dev libfmt-dev libnlopt-cxx-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  chromium chromium-driver python3-selenium)

install_dependencies() {
  local missing=()
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "run.sh: installing ${missing[*]}"
  local sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

# Every C++ file against .clang-format (about a second for the whole tree).
check_format() {
  local bad
  bad=$(git ls-files '*.cpp' '*.hpp' | xargs clang-format --dry-run 2>&1 | grep -o '^[^:]*:[0-9]*' | sort -u | head -20 || true)
  if [ -n "$bad" ]; then
    echo "run.sh: not formatted as .clang-format says (fix: clang-format -i FILE):" >&2
    echo "$bad" >&2
    exit 1
  fi
}

# clang-tidy (.clang-tidy) on the C++ sources the newest commit changed; the headers they
# include are checked with them. Needs build/release's compile_commands.json.
check_tidy() {
  git rev-parse -q --verify HEAD~1 >/dev/null || { echo "run.sh: tidy: no parent commit to compare with"; return 0; }
  local files
  files=$(git diff --name-only --diff-filter=d HEAD~1 HEAD -- '*.cpp' | grep -v '^tests/fuzz/' || true)
  [ -z "$files" ] && { echo "run.sh: tidy: the newest commit changes no C++ source"; return 0; }
  echo "run.sh: tidy on $(echo "$files" | wc -l) changed source(s)"
  echo "$files" | xargs -P "$jobs" -n 1 clang-tidy -p build/release --quiet
}

# configure DIR [cmake args...]
configure() {
  local dir=$1; shift
  local launcher=()
  # ccache with paths relative to the checkout, so another clone reuses the cache.
  command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache) && export CCACHE_BASEDIR="$here"
  cmake -S "$here" -B "$dir" -G Ninja "${launcher[@]}" "$@" >/dev/null
}

build_release() {
  configure build/release -DCMAKE_BUILD_TYPE=Release
  cmake --build build/release -j "$jobs" "$@"
}

cmd=${1:-}
case "$cmd" in
  demo)
    install_dependencies
    build_release --target palpate
    mkdir -p build/demo
    rm -f build/demo/demo.db build/demo/demo.db-wal build/demo/demo.db-shm
    build/release/app/palpate scan --config fixtures/paper_phantom.toml --db build/demo/demo.db \
      --map-out build/demo/paper_phantom_map.png
    echo "run.sh: the map is build/demo/paper_phantom_map.png; the database build/demo/demo.db"
    ;;
  test)
    install_dependencies
    check_format
    build_release
    check_tidy
    # Device code under AddressSanitizer and UndefinedBehaviorSanitizer.
    configure build/asan -DCMAKE_BUILD_TYPE=Debug -DPALP_SANITIZE=ON -DPALP_BUILD_BENCH=OFF
    cmake --build build/asan -j "$jobs" --target palp_devices_tests palp_sim_tests
    for suite in palp_devices_tests palp_sim_tests; do
      ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 build/asan/tests/$suite --gtest_brief=1
    done
    # libFuzzer runs of the device line parsers, about 20 s each.
    configure build/fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
      -DPALP_FUZZ=ON -DPALP_BUILD_TESTS=OFF -DPALP_BUILD_BENCH=OFF
    cmake --build build/fuzz -j "$jobs" --target fuzz_targets
    for f in build/fuzz/tests/fuzz_*; do
      [ -x "$f" ] || continue
      echo "run.sh: fuzzing $(basename "$f") for ${PALP_FUZZ_SECONDS:-20} s"
      corpus=$(mktemp -d)
      seeds="tests/fuzz/corpus/$(basename "$f")"
      [ -d "$seeds" ] && cp "$seeds"/* "$corpus"/ 2>/dev/null || true
      "$f" -max_total_time="${PALP_FUZZ_SECONDS:-20}" "$corpus" > "$corpus.log" 2>&1 || { tail -n 40 "$corpus.log"; exit 1; }
      tail -n 1 "$corpus.log"
      rm -rf "$corpus" "$corpus.log"
    done
    # The whole suite last, so its summary closes the output.
    cd build/release && ctest --output-on-failure -j "$jobs" --timeout 900
    ;;
  bench)
    install_dependencies
    build_release --target palp_bench
    build/release/tests/palp_bench "${@:2}"
    ;;
  build)
    install_dependencies
    build_release
    ;;
  *)
    echo "usage: ./run.sh demo|test|bench|build" >&2
    exit 2
    ;;
esac
