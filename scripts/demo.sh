#!/usr/bin/env bash
# The README's main command: install what is missing, build, start the three
# services on loopback, run `toonstyle demo` (generate sample motion, import
# it, train an NNSF model, translate one character's walk into another's
# style, render the target character's drawing doing it side by side as
# MP4, and the same as skeletons), then stop the services.
#   scripts/demo.sh [--out DIR] [--quick]     (default DIR: ./demo-out)
set -euo pipefail
cd "$(dirname "$0")/.."
# Only what the demo runs: the three services and the client (no tests).
TOONSTYLE_TARGETS="toonstyle toonstyle-extractor toonstyle-model toonstyle-renderer" scripts/setup.sh

PRESET="${TOONSTYLE_PRESET:-release}"
BIN="build/${PRESET}"
OUT="demo-out"
ARGS=()
while (($#)); do
  case "$1" in
    --out) OUT="$2"; shift 2 ;;
    *) ARGS+=("$1"); shift ;;
  esac
done
mkdir -p "$OUT"
RUN="$(mktemp -d)"
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${PIDS[@]}"; do wait "$p" 2>/dev/null || true; done
  rm -rf "$RUN"
}
trap cleanup EXIT

start() {  # name binary extra-args...
  local name="$1" bin="$2"; shift 2
  "$BIN/$bin" --address=127.0.0.1:0 --port_file="$RUN/$name.port" "$@" \
    2>"$OUT/$name.log" &
  PIDS+=($!)
}
start extractor services/extractor/toonstyle-extractor
start model services/model/toonstyle-model --data_dir="$OUT/data"
start renderer services/renderer/toonstyle-renderer
for name in extractor model renderer; do
  for _ in $(seq 1 300); do [[ -s "$RUN/$name.port" ]] && break; sleep 0.1; done
  [[ -s "$RUN/$name.port" ]] || { echo "demo: $name did not start, see $OUT/$name.log" >&2; exit 1; }
done
export TOONSTYLE_EXTRACTOR="127.0.0.1:$(cat "$RUN/extractor.port")"
export TOONSTYLE_MODEL="127.0.0.1:$(cat "$RUN/model.port")"
export TOONSTYLE_RENDERER="127.0.0.1:$(cat "$RUN/renderer.port")"
echo "demo: services on $TOONSTYLE_EXTRACTOR (extractor), $TOONSTYLE_MODEL (model), $TOONSTYLE_RENDERER (renderer)" >&2
"$BIN/client/toonstyle" demo --out "$OUT" "${ARGS[@]}"
