#!/usr/bin/env bash
# Installs everything chor needs on a fresh Debian 12 machine (as root, or with
# sudo), then configures and builds it in ./build. Safe to run again.
#   CHOR_WERROR=ON  scripts/setup.sh   warnings are errors (CI)
#   CHOR_BUILD_TYPE=Debug scripts/setup.sh
#   CHOR_DEBUG_INFO=-g1 scripts/setup.sh   line tables only (CI: a quarter faster build)
#   CHOR_MPI=OFF scripts/setup.sh     without data-parallel training (no OpenMPI)
#   CHOR_PYTHON=OFF scripts/setup.sh  without the Python module (import chor)
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  cmake ninja-build g++ pkg-config  # the build
  libopenblas-openmp-dev         # the BLAS under the numeric core, its OpenMP build (shares our threads)
  clang libclang-rt-14-dev       # libFuzzer and the sanitizers' runtimes
  libomp-14-dev                  # clang's OpenMP runtime, for the fuzz build
  libgtest-dev                   # unit tests
  libcli11-dev                   # the command line
  nlohmann-json3-dev             # JSON sidecars, manifests, joint maps
  libfmt-dev                     # formatting of messages and tables
  python3-numpy                  # the test that Python users can load our files with numpy alone
  python3-dev pybind11-dev python3-pybind11  # import chor: the Python module (pybind11 bindings on the library)
  python3-pytest                 # the Python module's tests
  libcairo2-dev                  # 2D drawing of stick figures and plots (PNG, SVG)
  ffmpeg                         # the encoder chor render pipes its frames to (MP4, GIF), and ffprobe for its tests
  libcpp-httplib-dev             # chor studio's local HTTP server (cpp-httplib; Debian's build, found by pkg-config)
  openmpi-bin libopenmpi-dev     # data-parallel training under mpirun (OpenMPI); MPI starts only under a launcher
  universal-ctags                # the size-limits test measures functions with it (scripts/check_sizes.sh)
  liblo-dev                      # OSC over UDP for live patches (generate --stream --osc, session, studio)
  liblo-tools                    # oscdump: the real OSC receiver the OSC tests listen with
)

sudo_if_needed() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  sudo_if_needed apt-get update -qq
  sudo_if_needed env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# chor studio's front end: three.js from npm into web/node_modules (the
# studio serves it from there; nothing is fetched from a CDN at run time).
if command -v npm >/dev/null 2>&1; then
  npm ci --prefix web --no-audit --no-fund >/dev/null
else
  echo "setup: npm not found: skipping web/ (chor studio's 3D view needs three.js: install Node.js and run npm ci --prefix web)"
fi

cmake -S . -B build -G Ninja \
  -DCMAKE_BUILD_TYPE="${CHOR_BUILD_TYPE:-RelWithDebInfo}" \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 ${CHOR_DEBUG_INFO:--g} -DNDEBUG" \
  -DCHOR_WERROR="${CHOR_WERROR:-OFF}" -DCHOR_MPI="${CHOR_MPI:-ON}" -DCHOR_PYTHON="${CHOR_PYTHON:-ON}" >/dev/null
cmake --build build
echo "setup: built ./build/chor"

# import chor for Debian's python3 (the one the module is built for) from any
# folder: a .pth file in its user site-packages naming build/python. With
# CHOR_PYTHON=OFF there is no module, and no .pth.
if [ -d build/python/chor ]; then
  site=$(/usr/bin/python3 -m site --user-site)
  mkdir -p "$site"
  echo "$PWD/build/python" > "$site/chor.pth"
  echo "setup: import chor finds $PWD/build/python (through $site/chor.pth)"
fi
