# Two-stage image holding the three toonstyle services and the CLI.
#   docker build -f deploy/Dockerfile -t toonstyle:latest .
# BASE_IMAGE lets machines without a registry use a locally imported Debian
# 12 root filesystem (see scripts/compose_test.sh).
ARG BASE_IMAGE=debian:bookworm-slim

FROM ${BASE_IMAGE} AS build
RUN apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
      --no-install-recommends build-essential cmake ninja-build pkg-config \
      libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler \
      libeigen3-dev libopencv-dev libspdlog-dev nlohmann-json3-dev \
      libyaml-cpp-dev libsqlite3-dev libssl-dev libgtest-dev libgmock-dev \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY CMakeLists.txt CMakePresets.json ./
COPY cmake cmake
COPY proto proto
COPY core core
COPY services services
COPY client client
COPY bench bench
COPY tests tests
RUN cmake -S . -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF \
    && cmake --build /build --target toonstyle-extractor toonstyle-model \
         toonstyle-renderer toonstyle -j"$(nproc)"

FROM ${BASE_IMAGE} AS runtime
RUN apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
      --no-install-recommends libgrpc++1.51 libgrpc29 libprotobuf32 \
      libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406 \
      libopencv-videoio406 libspdlog1.10 libfmt9 libyaml-cpp0.7 libsqlite3-0 \
      libssl3 ca-certificates \
    && rm -rf /var/lib/apt/lists/*
COPY --from=build /build/services/extractor/toonstyle-extractor \
                  /build/services/model/toonstyle-model \
                  /build/services/renderer/toonstyle-renderer \
                  /build/client/toonstyle /usr/local/bin/
RUN useradd --system --home /data toonstyle && mkdir -p /data /out \
    && chown toonstyle /data /out
USER toonstyle
VOLUME ["/data"]
