#!/usr/bin/env bash
# Test rollbot_gym as the other RL libraries use it (TorchRL, skrl, Tianshou, rl-zoo3: tests/test_clients.py),
# in an environment of its own, with the versions the client matrix was run with.
#
# Usage: bash scripts/test_clients.sh [pytest arguments]
#   VENV=/path/to/venv   where the environment goes (default: .venv-clients in the repo)
#   PYTHON=python3.11    the interpreter it is made from
# With no arguments it runs tests/test_clients.py (the main suite tests the rest under the same Gymnasium).
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
VENV=${VENV:-.venv-clients}
if [ ! -x "$VENV/bin/python" ]; then
  "$PYTHON" -m venv "$VENV"
  # keep git from listing the environment when it lies inside the repo
  echo '*' > "$VENV/.gitignore"
fi
PIP=("$VENV/bin/python" -m pip install -q --disable-pip-version-check)
# torch first, pinned: the CPU wheel of this machine; an unpinned torch pulls a multi-GB CUDA build.
"${PIP[@]}" torch==2.13.0
# The clients at the versions the matrix was run with: the clients extra pins them (pyproject.toml).
"${PIP[@]}" -e ".[clients,dev]" torch==2.13.0
"$VENV/bin/python" - <<'PY'
import gymnasium, mujoco, rl_zoo3, skrl, tianshou, torch, torchrl
print(f"clients env: torchrl {torchrl.__version__}, skrl {skrl.__version__}, tianshou {tianshou.__version__}, "
      f"rl_zoo3 {rl_zoo3.__version__}, "
      f"gymnasium {gymnasium.__version__}, mujoco {mujoco.__version__}, torch {torch.__version__}")
PY
if [ "$#" -eq 0 ]; then
  set -- tests/test_clients.py
fi
exec "$VENV/bin/python" -m pytest -q "$@"
