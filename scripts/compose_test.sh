#!/usr/bin/env bash
# Proves docker-compose.yml works without a Docker engine or a registry, the
# way /work/shared/docs/containers.md describes: a private podman instance
# under a work folder, a Debian 12 base image made with debootstrap, the
# toonstyle image built from deploy/Dockerfile, podman's Docker-compatible
# API on a unix socket, then
#   docker-compose -p toonstyle-ci --profile test up --exit-code-from demo
# and the demo container's exit code is this script's exit code.
#
# Usage (as root): scripts/compose_test.sh [--prepare]
#   --prepare   stop after the base image and the package layers
#               (deploy/Dockerfile stages build-deps, runtime-deps): no compile.
# Environment:
#   TOONSTYLE_COMPOSE_WORK   work folder (default /tmp/toonstyle-compose)
#   TOONSTYLE_EXTRACTOR_PORT / _MODEL_PORT / _RENDERER_PORT
#                            host ports (default 58051 / 58052 / 58053)
#   TOONSTYLE_BUILD_JOBS     compile jobs inside the build (default 2)
#   TOONSTYLE_COMPOSE_REBUILD=0  reuse localhost/toonstyle:latest if present
#                            (default 1: rebuild, cheap through the layer cache)
set -euo pipefail
cd "$(dirname "$0")/.."
REPO="$(pwd)"

PREPARE_ONLY=0
case "${1:-}" in
  --prepare) PREPARE_ONLY=1 ;;
  "") ;;
  -h|--help) sed -n '2,19p' "$0"; exit 0 ;;
  *) echo "compose_test: unknown argument $1 (see --help)" >&2; exit 2 ;;
esac

WORK="${TOONSTYLE_COMPOSE_WORK:-/tmp/toonstyle-compose}"
export TOONSTYLE_EXTRACTOR_PORT="${TOONSTYLE_EXTRACTOR_PORT:-58051}"
export TOONSTYLE_MODEL_PORT="${TOONSTYLE_MODEL_PORT:-58052}"
export TOONSTYLE_RENDERER_PORT="${TOONSTYLE_RENDERER_PORT:-58053}"
BASE_IMAGE=localhost/debian-bookworm:base
export TOONSTYLE_BASE_IMAGE="$BASE_IMAGE"
IMAGE=localhost/toonstyle:latest
PROJECT=toonstyle-ci
JOBS="${TOONSTYLE_BUILD_JOBS:-2}"

T_START=$SECONDS
log() { echo "compose_test [$((SECONDS - T_START)) s]: $*" >&2; }
die() { log "FAILED: $*"; exit 1; }

[ "$(id -u)" -eq 0 ] || die "run as root (rootful podman, apt-get, debootstrap)"

# --- 1. Packages (--no-install-recommends, or apt pulls in docker.io). ---
INIT_BIN=""
find_init() {
  for p in /usr/libexec/podman/catatonit /usr/bin/catatonit /usr/bin/tini \
           /usr/bin/dumb-init; do
    if [ -x "$p" ]; then INIT_BIN="$p"; return 0; fi
  done
  return 1
}
missing=()
for cmd in podman runc docker-compose debootstrap; do
  command -v "$cmd" >/dev/null || missing+=("$cmd")
done
# `init: true` needs an init binary; podman only recommends catatonit.
find_init || missing+=(catatonit)
if [ "${#missing[@]}" -gt 0 ]; then
  log "installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null ||
    { apt-get update -qq && apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null; }
  find_init || die "no init binary for 'init: true' after installing catatonit"
fi

# --- 2. Private podman instance under $WORK. ---
mkdir -p "$WORK"/{run/libpod,storage/libpod,storage/volumes,networks,graph,runroot}
cat > "$WORK/containers.conf" <<EOF
[containers]
default_ulimits = ["nofile=20000:20000", "nproc=32768:32768"]
netns = "host"
init_path = "$INIT_BIN"
[engine]
runtime = "runc"
cgroup_manager = "cgroupfs"
events_logger = "file"
tmp_dir = "$WORK/run/libpod"
static_dir = "$WORK/storage/libpod"
volume_path = "$WORK/storage/volumes"
[network]
network_config_dir = "$WORK/networks"
EOF
cat > "$WORK/storage.conf" <<EOF
[storage]
driver = "overlay"
graphroot = "$WORK/graph"
runroot = "$WORK/runroot"
EOF
export CONTAINERS_CONF="$WORK/containers.conf"
export CONTAINERS_STORAGE_CONF="$WORK/storage.conf"
log "podman instance in $WORK ($(podman --version))"

# --- 3. Base image from debootstrap (no registry). ---
if ! podman image exists "$BASE_IMAGE"; then
  sources=/etc/apt/sources.list.d/debian.sources
  mirror="$(awk '/^URIs:/ && $2 !~ /security/ {print $2; exit}' "$sources")"
  [ -n "$mirror" ] || die "no mirror URI in $sources"
  rootfs="$WORK/rootfs"
  rm -rf "$rootfs"
  log "debootstrap bookworm from $mirror"
  debootstrap --variant=minbase bookworm "$rootfs" "$mirror" > "$WORK/debootstrap.log" 2>&1 ||
    die "debootstrap failed, see $WORK/debootstrap.log"
  cp "$sources" "$rootfs/etc/apt/sources.list.d/debian.sources"
  rm -f "$rootfs/etc/apt/sources.list"
  tar -C "$rootfs" -c . | podman import --change 'CMD ["/bin/bash"]' - "$BASE_IMAGE" >/dev/null
  rm -rf "$rootfs"
  log "imported $BASE_IMAGE"
else
  log "$BASE_IMAGE present"
fi

# --- 4. The toonstyle image. ---
build() {  # build [extra podman build args...]
  podman build --network=host --layers \
    --ignorefile deploy/Dockerfile.dockerignore -f deploy/Dockerfile \
    --build-arg BASE_IMAGE="$BASE_IMAGE" --build-arg JOBS="$JOBS" "$@" .
}
if [ "$PREPARE_ONLY" -eq 1 ]; then
  log "building package layers only (build-deps, runtime-deps)"
  build --target build-deps -t localhost/toonstyle-build-deps:latest > "$WORK/build-deps.log" 2>&1 ||
    die "build-deps stage failed, see $WORK/build-deps.log"
  build --target runtime-deps -t localhost/toonstyle-runtime-deps:latest > "$WORK/runtime-deps.log" 2>&1 ||
    die "runtime-deps stage failed, see $WORK/runtime-deps.log"
  log "prepared; rerun without --prepare for the full test"
  exit 0
fi
if [ "${TOONSTYLE_COMPOSE_REBUILD:-1}" = 1 ] || ! podman image exists "$IMAGE"; then
  log "building $IMAGE (log: $WORK/build.log)"
  build -t "$IMAGE" > "$WORK/build.log" 2>&1 || { tail -30 "$WORK/build.log" >&2; die "image build failed"; }
fi
log "image size: $(podman image inspect --format '{{.Size}}' "$IMAGE") bytes"

# Every binary must find all its shared libraries in the runtime stage.
lddout="$(podman run --rm --network=host "$IMAGE" sh -c \
  'for b in /usr/local/bin/toonstyle*; do echo "== $b"; ldd "$b"; done')"
if grep -q "not found" <<<"$lddout"; then
  grep -E "^==|not found" <<<"$lddout" >&2
  die "missing shared libraries in $IMAGE"
fi
log "ldd: all libraries of $(grep -c '^==' <<<"$lddout") binaries resolved"

# --- 5. Docker-compatible API and compose. ---
SOCK="$WORK/podman.sock"
rm -f "$SOCK"
podman system service --time=0 "unix://$SOCK" > "$WORK/service.log" 2>&1 &
SERVICE_PID=$!
export DOCKER_HOST="unix://$SOCK"
compose() { docker-compose -p "$PROJECT" --profile test "$@"; }
cleanup() {
  set +e
  log "compose down (twice: the first can leave a namespace holder)"
  compose down --volumes --remove-orphans --timeout 15 >> "$WORK/compose.log" 2>&1
  compose down --volumes --remove-orphans --timeout 15 >> "$WORK/compose.log" 2>&1
  kill "$SERVICE_PID" 2>/dev/null
  wait "$SERVICE_PID" 2>/dev/null
  rm -f "$SOCK"
}
trap cleanup EXIT
for _ in $(seq 100); do [ -S "$SOCK" ] && break; sleep 0.1; done
[ -S "$SOCK" ] || die "podman system service did not create $SOCK (see $WORK/service.log)"

# A previous interrupted run may have left containers behind.
compose down --volumes --remove-orphans --timeout 15 > "$WORK/compose.log" 2>&1 || true
log "compose up (ports $TOONSTYLE_EXTRACTOR_PORT/$TOONSTYLE_MODEL_PORT/$TOONSTYLE_RENDERER_PORT)"
rc=0
compose up --abort-on-container-exit --exit-code-from demo || rc=$?

# Keep the demo's outputs for inspection before `down --volumes` drops them.
rm -rf "$WORK/out"
mkdir -p "$WORK/out"
if podman run --rm -v "${PROJECT}_toonstyle-out:/out:ro" -v "$WORK/out:/copy" \
     --user root "$IMAGE" sh -c 'cp -r /out/. /copy/' 2>/dev/null &&
   [ -s "$WORK/out/demo.mp4" ]; then
  log "demo output: $WORK/out/demo.mp4 ($(stat -c %s "$WORK/out/demo.mp4") bytes)"
else
  log "no demo.mp4 in the demo's output volume"
  [ "$rc" -ne 0 ] || rc=1
fi
log "demo exit code $rc"
exit "$rc"
