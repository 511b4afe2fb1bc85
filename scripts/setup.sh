#!/usr/bin/env bash
# Set up admbench on a new machine: system packages, a virtual environment in .venv, the package.
# Idempotent: re-running skips what is already there. Override the interpreter with PYTHON=...
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON=${PYTHON:-python3}
VENV=${VENV:-.venv}

# open3d's wheel links against libusb-1.0 (Debian/Ubuntu package libusb-1.0-0).
if command -v dpkg >/dev/null 2>&1 && ! dpkg -s libusb-1.0-0 >/dev/null 2>&1; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  echo "[setup] installing Debian package libusb-1.0-0"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq libusb-1.0-0 >/dev/null
fi

if [ ! -x "$VENV/bin/python" ]; then
  echo "[setup] creating virtual environment $VENV"
  "$PYTHON" -m venv "$VENV"
fi
PIP="$VENV/bin/python -m pip --disable-pip-version-check"
$PIP install -q --upgrade pip
# The CPU build of torch first, pinned: a bare `torch` requirement would pull a multi-GB CUDA build.
# GPU users can install any torch in the range pyproject.toml admits before running this script.
if ! "$VENV/bin/python" -c "import torch" >/dev/null 2>&1; then
  echo "[setup] installing torch==2.13.0 (CPU)"
  $PIP install -q torch==2.13.0
fi
echo "[setup] installing admbench and its dependencies"
$PIP install -q -e ".[test]"
"$VENV/bin/admbench" --version
