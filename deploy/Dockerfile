# Two-stage image holding the three toonstyle services and the CLI.
#   docker build -f deploy/Dockerfile -t toonstyle:latest .
# BASE_IMAGE lets machines without a registry use a locally imported Debian
# 12 root filesystem (see scripts/compose_test.sh). The package layers are
# stages of their own (build-deps, runtime-deps) so that they can be built
# and cached before the compile (`--target runtime-deps`).
ARG BASE_IMAGE=debian:bookworm-slim

# Compilers and -dev packages (Debian 12 versions, the ones the project
# is developed against). No GoogleTest: the image is built without tests.
FROM ${BASE_IMAGE} AS build-deps
RUN apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
      --no-install-recommends build-essential cmake ninja-build pkg-config \
      libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler \
      libabsl-dev libeigen3-dev libopencv-dev libspdlog-dev nlohmann-json3-dev \
      libyaml-cpp-dev libsqlite3-dev libssl-dev \
      libavcodec-dev libavformat-dev libavutil-dev libswscale-dev \
    && rm -rf /var/lib/apt/lists/*

# Only the shared libraries the four binaries load (checked with ldd by
# scripts/compose_test.sh). OpenCV's packages drag in Mesa's DRI drivers and
# LLVM (about 160 MB) that nothing here loads (no OpenGL context is ever
# made), so they are purged in the same layer, along with docs and
# translations; a derived image must not `apt-get install` over this.
FROM ${BASE_IMAGE} AS runtime-deps
RUN apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
      --no-install-recommends libgrpc++1.51 libgrpc29 libprotobuf32 \
      libabsl20220623 libopencv-core406 libopencv-imgproc406 \
      libopencv-imgcodecs406 libopencv-videoio406 libspdlog1.10 libfmt9 \
      libyaml-cpp0.7 libsqlite3-0 libssl3 \
      libavcodec59 libavformat59 libavutil57 libswscale6 \
    && rm -rf /var/lib/apt/lists/* \
    && dpkg --purge --force-depends libgl1-mesa-dri libllvm15 libz3-4 \
    && rm -rf /usr/share/doc/* /usr/share/man/* /usr/share/locale/* \
    && useradd --system --home /data toonstyle && mkdir -p /data /out \
    && chown toonstyle /data /out

FROM build-deps AS build
# Parallel compile jobs; 0 means nproc.
ARG JOBS=0
WORKDIR /src
COPY CMakeLists.txt CMakePresets.json ./
COPY cmake cmake
COPY proto proto
COPY core core
COPY services services
COPY client client
COPY bench bench
COPY tests tests
RUN jobs="${JOBS}"; [ "$jobs" -gt 0 ] || jobs="$(nproc)"; \
    cmake -S . -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF \
    && cmake --build /build --target toonstyle-extractor toonstyle-model \
         toonstyle-renderer toonstyle -j"$jobs" \
    && strip /build/services/extractor/toonstyle-extractor \
         /build/services/model/toonstyle-model \
         /build/services/renderer/toonstyle-renderer /build/client/toonstyle

FROM runtime-deps AS runtime
COPY --from=build /build/services/extractor/toonstyle-extractor \
                  /build/services/model/toonstyle-model \
                  /build/services/renderer/toonstyle-renderer \
                  /build/client/toonstyle /usr/local/bin/
USER toonstyle
WORKDIR /data
VOLUME ["/data"]
CMD ["toonstyle", "--help"]
