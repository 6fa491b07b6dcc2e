# Sourced by scripts/demo and scripts/test: create .venv on first use and install fictload
# into it (editable) with the extras in FICTLOAD_EXTRAS (scripts/test: "test", every extra
# and the tools; scripts/demo: none, the core is enough); reinstall only when pyproject.toml
# changes or more extras are wanted. One line per step on stderr; pip's own output goes to
# .venv/install.log, shown only when a step fails.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
PY="${PYTHON:-python3}"
EXTRAS="${FICTLOAD_EXTRAS-test}"
LOG="$VENV/install.log"

_step() {  # _step WHAT COMMAND...: one progress line; the command's output to the log
  local what="$1" start=$SECONDS
  shift
  printf 'setup: %s ...' "$what" >&2
  if "$@" >>"$LOG" 2>&1; then
    printf ' done (%d s)\n' $((SECONDS - start)) >&2
  else
    printf ' FAILED; the last lines of %s:\n' "$LOG" >&2
    tail -n 25 "$LOG" >&2
    exit 1
  fi
}

if [ ! -x "$VENV/bin/python" ]; then
  mkdir -p "$VENV"
  _step "creating $VENV" "$PY" -m venv "$VENV"
fi
STAMP="$VENV/.fictload-installed"
WANT="$(sha256sum "$ROOT/pyproject.toml" | cut -d' ' -f1)"
HAVE="$(cat "$STAMP" 2>/dev/null || true)"
# "test" holds every extra, so an install for the tests serves the demo too.
if [ "$HAVE" != "$WANT $EXTRAS" ] && [ "$HAVE" != "$WANT test" ]; then
  _step "updating pip" "$VENV/bin/python" -m pip install --upgrade pip
  _step "installing fictload${EXTRAS:+[$EXTRAS]} and its dependencies (first time: a few minutes)" \
    "$VENV/bin/python" -m pip install -e "$ROOT${EXTRAS:+[$EXTRAS]}"
  echo "$WANT $EXTRAS" > "$STAMP"
fi
export MPLBACKEND=Agg
