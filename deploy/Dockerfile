# The sgalign service image: sgalign-server (front end, or a whole service with in-process
# workers), sgalign-worker (Redis backend) and the sgalign command-line client, with the
# shipped model. Build from the repository root:
#
#   docker build -f deploy/Dockerfile -t sgalign .
#   podman build -f deploy/Dockerfile --format docker --network=host -t sgalign .
#
# Stages: `build` (Debian 12 with the toolchain and -dev packages) compiles the three binaries
# and stages them, debug information stripped, with the list of Debian packages that hold the
# shared libraries they load (deploy/stage-binaries.sh: ldd + dpkg -S where the binaries are,
# so the list cannot go stale); `binaries` is that staged folder (bin/, runtime-packages.txt);
# `assets` gathers the entry point, the health probe and the shipped model; the runtime stage
# starts again from the base image and installs only the listed packages. No compiler, header
# or -dev package reaches it.
#
# Binaries built on the host instead (CI: scripts/build.sh on Debian 12, the same sources and
# flags): stage them there and hand the folder in as the build context `binaries`, which
# replaces the stage of that name, so the build stage is skipped (no toolchain, no compile):
#
#   sh deploy/stage-binaries.sh build build/staged
#   podman build -f deploy/Dockerfile --build-context binaries=build/staged ... .
#   docker build -f deploy/Dockerfile --build-context binaries=build/staged ... .
#
# (podman 4.3 / buildah 1.28 skip a stage that a named context replaces; they do not resolve a
# default ARG value in `FROM ${ARG}` when they decide which stages to skip, so the choice is
# made with the context, not with a build argument.)
#
# Build arguments:
#   BASE_IMAGE   Debian 12 image of every stage                 [debian:bookworm-slim]
#   BUILD_JOBS   parallel compile jobs                          [2]
#   CCACHE_DIR   compiler cache inside the build; the default is a cache mount that survives
#                between builds; deploy/podman-test.sh points it at a bind-mounted host cache
#                                                               [/ccache]
# docs/deploy.md has the configuration (environment variables, ports, volumes).

ARG BASE_IMAGE=debian:bookworm-slim

FROM ${BASE_IMAGE} AS build
ARG DEBIAN_FRONTEND=noninteractive
# The -dev packages of scripts/install-deps.sh that the three binaries need (no test,
# benchmark or training packages), and three.js for the map viewer (libjs-three).
RUN --mount=type=cache,target=/var/cache/apt,sharing=locked \
    --mount=type=cache,target=/var/lib/apt/lists,sharing=locked \
    rm -f /etc/apt/apt.conf.d/docker-clean \
 && apt-get update -qq \
 && apt-get install -y -qq --no-install-recommends \
      build-essential cmake pkg-config ccache \
      libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler grpc-proto \
      libssl-dev libeigen3-dev libceres-dev libpcl-dev libqhull-dev libhiredis-dev \
      prometheus-cpp-dev nlohmann-json3-dev libcli11-dev libspdlog-dev libfmt-dev \
      libcpp-httplib-dev \
      libnanoflann-dev libjs-three \
 >/dev/null

# Only the folders the binaries are built from, so edits elsewhere (docs, tests, deploy) keep
# the layers above and the compile cache valid.
WORKDIR /src
COPY CMakeLists.txt ./
COPY cmake cmake
COPY proto proto
COPY sgalign sgalign
COPY service service
COPY worker worker
COPY client client
COPY tools tools

ARG BUILD_JOBS=2
ARG CCACHE_DIR=/ccache
# The same build type and warning flags as scripts/build.sh, so the compile commands match a
# host build and a shared compiler cache serves both (CMakeLists.txt makes ccache ignore the
# source and build folders' absolute paths).
RUN --mount=type=cache,target=/ccache \
    export CCACHE_DIR="${CCACHE_DIR}" CCACHE_STATSLOG=/tmp/ccache-stats.log \
 && cmake -S /src -B /src/build -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSGALIGN_WERROR=ON \
      -DSGALIGN_BUILD_TESTS=OFF -DSGALIGN_BUILD_BENCHMARKS=OFF >/dev/null \
 && cmake --build /src/build -j "${BUILD_JOBS}" --target sgalign-server sgalign-worker sgalign \
 && { ccache --show-log-stats | grep -E '^ *(Hits|Misses):' || true; }

# The three binaries, debug information stripped (symbols kept for stack traces), and the
# runtime package list, under /binaries.
COPY deploy/runtime-packages.sh deploy/stage-binaries.sh /src/deploy/
RUN sh deploy/stage-binaries.sh /src/build /binaries && cat /binaries/runtime-packages.txt

# bin/{sgalign-server,sgalign-worker,sgalign}, share/sgalign/viewer/ (the map viewer's files)
# and runtime-packages.txt. `--build-context binaries=DIR` replaces this stage (and so the
# build stage) with a folder of that layout.
FROM scratch AS binaries
COPY --from=build /binaries/ /

# The entry point, the health probe, and the shipped model and its vocabulary: models/ and
# data/vocab/ when the build context has them, both into one folder (a model names its
# vocabulary file, looked up next to it). The bracket patterns match nothing, without an
# error, where a folder is absent, so an image built before a model ships still builds (the
# server then serves a random-init model and says so in its log; the worker needs --model).
FROM ${BASE_IMAGE} AS assets
COPY deploy/entrypoint.sh deploy/healthcheck.sh /src/deploy/
RUN mkdir -p /stage/bin /stage/share/sgalign/models \
 && install -m 0755 /src/deploy/entrypoint.sh /stage/bin/sgalign-entrypoint \
 && install -m 0755 /src/deploy/healthcheck.sh /stage/bin/sgalign-healthcheck
COPY deploy/README.md model[s] /stage/share/sgalign/models/
COPY deploy/README.md data/voca[b] /stage/share/sgalign/models/
RUN rm -f /stage/share/sgalign/models/README.md && ls -la /stage/share/sgalign/models

FROM ${BASE_IMAGE} AS runtime
ARG DEBIAN_FRONTEND=noninteractive
COPY --from=binaries /runtime-packages.txt /tmp/runtime-packages.txt
RUN apt-get update -qq \
 && xargs -a /tmp/runtime-packages.txt apt-get install -y -qq --no-install-recommends >/dev/null \
 && apt-get clean \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin /var/log/apt/* /var/log/dpkg.log \
      /tmp/runtime-packages.txt \
 && echo 'sgalign:x:10001:10001:sgalign:/var/lib/sgalign:/usr/sbin/nologin' >> /etc/passwd \
 && echo 'sgalign:x:10001:' >> /etc/group \
 && mkdir -p /var/lib/sgalign && chown 10001:10001 /var/lib/sgalign

COPY --from=binaries /bin/ /usr/local/bin/
COPY --from=binaries /share/ /usr/local/share/
COPY --from=assets /stage/bin/ /usr/local/bin/
COPY --from=assets /stage/share/ /usr/local/share/

# Listen beyond loopback inside the container (the binaries default to loopback); everything
# else is the binaries' defaults. Every flag --name is also SGALIGN_<NAME>.
ENV SGALIGN_LISTEN=0.0.0.0:50051 \
    SGALIGN_REST_LISTEN=0.0.0.0:8080 \
    SGALIGN_METRICS_LISTEN=0.0.0.0:9464
EXPOSE 50051 8080 9464

USER 10001:10001
WORKDIR /var/lib/sgalign
# /readyz on the metrics port (every process, front end and worker, serves it there).
HEALTHCHECK --interval=15s --timeout=5s --start-period=20s --retries=3 \
  CMD ["sgalign-healthcheck", "/readyz"]
ENTRYPOINT ["sgalign-entrypoint"]
CMD ["server"]

LABEL org.opencontainers.image.title="sgalign" \
      org.opencontainers.image.description="3D scene graph alignment service (SGAligner): front end, worker and client"
