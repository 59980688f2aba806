#!/usr/bin/env bash
# Build bench/.venv-dex: dex-retargeting 0.5.0 in its own environment, apart from the project's .venv, for
# the side-by-side benchmark (bench/dex_side.py). Safe to rerun: does nothing once dex_retargeting imports.
#
# Beyond its wheel's declared requirements (anytree, lxml, nlopt, numpy>=2, pin, pytransform3d, pyyaml),
# dex-retargeting 0.5.0 imports two packages it does not declare:
#   six    (dex_retargeting/yourdfpy.py)
#   torch  (dex_retargeting/optimizer.py: Huber loss and its gradient). 2.13.0 is the CPU build this
#          machine keeps under /opt/wheels; any other torch spec downloads gigabytes of CUDA wheels.
set -euo pipefail

BENCH_DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
VENV="$BENCH_DIR/.venv-dex"
PY="$VENV/bin/python"

if [ -x "$PY" ] && "$PY" -c "import dex_retargeting.retargeting_config" 2>/dev/null; then
    echo "dex_setup: $VENV already imports dex_retargeting; nothing to do"
    exit 0
fi

python3 -m venv "$VENV"
"$PY" -m pip install --quiet --upgrade pip
"$PY" -m pip install --quiet "dex-retargeting==0.5.0" "six" "torch==2.13.0"
"$PY" -c "import dex_retargeting.retargeting_config, torch, numpy, pinocchio, nlopt; \
print('dex_setup: ok; torch', torch.__version__, 'numpy', numpy.__version__, 'pinocchio', pinocchio.__version__)"
