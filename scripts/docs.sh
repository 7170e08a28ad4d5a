#!/usr/bin/env bash
# Build the documentation site into docs/_build/html/, every warning an error, then check its
# internal links and anchors. Installs what the build imports into .venv (scripts/install.sh): the
# docs extra, and the train and plots extras that the API reference's modules import.
# Usage: bash scripts/docs.sh [sphinx-build arguments]
#   DOCS_PYTHON=path/to/python bash scripts/docs.sh   builds with that interpreter, installing nothing
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -z "${DOCS_PYTHON:-}" ]; then
  EXTRAS=${EXTRAS:-docs,train,plots} bash scripts/install.sh
  DOCS_PYTHON=.venv/bin/python
fi
# MathJax 2 for the equations, served from the site itself (no CDN): Debian's libjs-mathjax.
if [ -z "${ROLLBOT_MATHJAX:-}" ] && [ ! -f /usr/share/javascript/mathjax/MathJax.js ] && [ "$(id -u)" = 0 ] \
    && command -v apt-get >/dev/null; then
  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libjs-mathjax fonts-mathjax) \
    || echo "warning: could not install libjs-mathjax; the pages will load MathJax from its CDN"
fi
start=$(date +%s)
"$DOCS_PYTHON" -m sphinx -b html -W --keep-going -q docs docs/_build/html "$@"
"$DOCS_PYTHON" docs/_scripts/check_links.py docs/_build/html
echo "built docs/_build/html/ in $(( $(date +%s) - start )) s"
