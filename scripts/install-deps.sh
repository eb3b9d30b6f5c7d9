#!/usr/bin/env bash
# Installs the Debian packages galvaplan needs to build, test, benchmark and plot.
# Idempotent: prints nothing and exits 0 when everything is present. Works as root or as a
# user with sudo. Usage: scripts/install-deps.sh [--print]   (--print lists the packages)
set -euo pipefail

packages=(
  # toolchain (a bare Debian 12 has no compiler or cmake)
  g++ make cmake pkg-config
  # libraries used by the build
  libeigen3-dev        # linear algebra, fixed-size states and Jacobians
  libcli11-dev         # command-line parsing
  nlohmann-json3-dev   # JSON output
  libyaml-cpp-dev      # scenario files
  coinor-libipopt-dev liblapack-dev libblas-dev  # Ipopt (its pkg-config links -llapack -lblas)
  libsuitesparse-dev libmumps-seq-dev  # the KKT solver: LDL and AMD, MUMPS as its fallback
  # OMPL 1.5; its CMake config also wants Boost's serialization, filesystem and system libraries
  libompl-dev libboost-serialization-dev libboost-filesystem-dev libboost-system-dev
  libnlopt-cxx-dev     # calibration: SLSQP, L-BFGS, MMA, BOBYQA
  # the Python module (pybind11, numpy in and out), its tests (pytest) and sweeps on Dask
  pybind11-dev python3-dev python3-numpy python3-pytest python3-distributed
  # tests and benchmarks (Boost.Odeint is the independent reference and the baseline)
  libgtest-dev libgmock-dev libbenchmark-dev libboost-dev
  # make fuzz: libFuzzer comes with clang's runtime
  clang libclang-rt-14-dev
  # plots (the plotting scripts run with Debian's python3)
  python3 python3-matplotlib
)

if [[ "${1:-}" == "--print" ]]; then
  printf '%s\n' "${packages[@]}"
  exit 0
fi

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done
[[ ${#missing[@]} -eq 0 ]] && exit 0

if [[ $(id -u) -eq 0 ]]; then
  sudo_cmd=()
elif command -v sudo >/dev/null 2>&1; then
  sudo_cmd=(sudo)
else
  echo "install-deps.sh: missing packages (${missing[*]}) and not root, and sudo is not available." >&2
  echo "install-deps.sh: as root run: apt-get install --no-install-recommends ${missing[*]}" >&2
  exit 1
fi

echo "install-deps.sh: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
