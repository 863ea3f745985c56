#!/usr/bin/env bash
# Install everything sphvof needs on a fresh Debian machine, idempotently:
#   - Debian packages: python3-venv, OpenFOAM (Debian's `openfoam`, ESI v1912), Chromium (the report and docs browser tests)
#   - a virtual environment .venv with sphvof, its Python dependencies and the test and docs tools
#     (editable install: pip install -e '.[test,docs]')
# Usage: bash scripts/install.sh            (from the repository root)
set -euo pipefail
cd "$(dirname "$0")/.."

need_apt=()
command -v interFoam >/dev/null 2>&1 || need_apt+=(openfoam)
command -v chromium >/dev/null 2>&1 || need_apt+=(chromium)
python3 -c 'import ensurepip, venv' >/dev/null 2>&1 || need_apt+=(python3-venv)
if [ ${#need_apt[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  echo "[install] apt-get install ${need_apt[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need_apt[@]}" >/dev/null
fi

if [ ! -x .venv/bin/python ]; then
  echo "[install] creating .venv"
  python3 -m venv .venv
fi
stamp=.venv/.sphvof-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  echo "[install] pip install -e .[test,docs]"
  .venv/bin/python -m pip install -q --upgrade pip
  .venv/bin/python -m pip install -q -e '.[test,docs]'
  touch "$stamp"
fi
echo "[install] ready: $(.venv/bin/python --version), $(command -v interFoam || echo 'no interFoam')"
