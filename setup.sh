#!/usr/bin/env bash
# One command from a fresh Debian 12 machine to a result:
#   ./setup.sh demo   installs what is missing, builds (Release) and runs `ledvae demo`
#   ./setup.sh test   installs what is missing, builds (Release) and runs the test suite, then the sanitized
#                     subset (scripts/sanitize.sh --subset; LEDVAE_SANITIZED_SUBSET=0 skips it)
#   ./setup.sh build  only installs and builds (also the Python module: PYTHONPATH=build/python python3 -c "import ledvae")
#   ./setup.sh fuzz [MINUTES] [TARGET...]   also installs clang-14 and libFuzzer, then runs scripts/fuzz.sh
#   ./setup.sh sanitize [CTEST ARGS]        builds with AddressSanitizer + UBSan (build-asan) and runs the tests
# Environment: BUILD_DIR (default build), JOBS (default: all cores).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$here"
action="${1:-demo}"
shift || true
build_dir="${BUILD_DIR:-build}"
jobs="${JOBS:-$(nproc)}"

packages=(cmake g++ make pkg-config libtorch-dev libvtk9-dev libcgal-dev libspectra-dev libeigen3-dev
          libboost-program-options-dev libgtest-dev nettle-dev nlohmann-json3-dev libopenblas0-pthread xvfb xauth chromium libjs-three
          libhts-dev libgloo-dev libopenmpi-dev openmpi-bin plink2 pybind11-dev python3-dev python3-numpy python3-pytest)
[[ "$action" == fuzz ]] && packages+=(libfuzzer-14-dev)
[[ "$action" == fuzz || "$action" == test || "$action" == sanitize ]] && packages+=(clang-14)  # the sanitized subset of `test` (scripts/sanitize.sh --subset)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  if [[ $(id -u) -eq 0 ]]; then as_root=(); elif command -v sudo >/dev/null; then as_root=(sudo); else
    echo "setup: these Debian packages are missing and I am not root: ${missing[*]}" >&2; exit 1; fi
  export DEBIAN_FRONTEND=noninteractive
  "${as_root[@]}" apt-get update -q
  "${as_root[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# LibTorch multiplies matrices through whatever libblas.so.3 the alternatives system selects;
# Debian's reference BLAS is about 7x slower than OpenBLAS here.
blas_link=libblas.so.3-$(dpkg-architecture -qDEB_HOST_MULTIARCH 2>/dev/null || echo x86_64-linux-gnu)
blas=$(update-alternatives --query "$blas_link" 2>/dev/null | sed -n 's/^Value: //p')
if [[ "$blas" != *openblas* ]]; then
  candidate=$(update-alternatives --query "$blas_link" 2>/dev/null | sed -n 's/^Alternative: \(.*openblas-pthread.*\)/\1/p' | head -1)
  if [[ -n "$candidate" && $(id -u) -eq 0 ]]; then
    update-alternatives --set "$blas_link" "$candidate" >/dev/null
    blas="$candidate"
  fi
fi
echo "setup: BLAS in use: ${blas:-unknown}"
[[ "$blas" == *openblas* ]] || echo "setup: warning: not OpenBLAS; LibTorch matrix products will be slow" >&2

if [[ "$action" == fuzz ]]; then exec scripts/fuzz.sh "$@"; fi
if [[ "$action" == sanitize ]]; then exec scripts/sanitize.sh "$@"; fi

configure_log=$(mktemp)
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release >"$configure_log" 2>&1 || { cat "$configure_log" >&2; exit 1; }
rm -f "$configure_log"
cmake --build "$build_dir" -j "$jobs"

run_with_display() {
  if [[ -n "${DISPLAY:-}" ]]; then "$@"; else xvfb-run -a -s "-screen 0 1280x1024x24" "$@"; fi
}

case "$action" in
  demo) run_with_display "$build_dir/cli/ledvae" demo "$@" ;;
  # Then the analysis layers again under ASan + UBSan (scripts/sanitize.sh --subset), so that no reader,
  # registration or statistics change lands unsanitized; LEDVAE_SANITIZED_SUBSET=0 leaves it out.
  test) (cd "$build_dir" && run_with_display ctest --output-on-failure -j "$jobs" "$@")
        if [[ "${LEDVAE_SANITIZED_SUBSET:-1}" != 0 ]]; then "$here/scripts/sanitize.sh" --subset; fi ;;
  build) ;;
  *) echo "usage: ./setup.sh demo|test|build|fuzz|sanitize" >&2; exit 2 ;;
esac
