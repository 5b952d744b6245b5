# vigil's container image: vigild, vigil-worker and vigil on the PATH, the
# web page in /usr/local/share/vigil/web, the project's maps in
# /usr/local/share/vigil/maps. Build from the repository's root:
#
#   docker build -f deploy/Dockerfile -t vigil .          # or podman build
#
# patrolling_sim's maps (Cumberland, ...) are not in the image: mount them
# read-only at /maps for vigild (deploy/docker-compose.yml does); workers
# fetch maps from vigild. Runs as the unprivileged user vigil (uid 10001);
# vigild keeps its SQLite file in /var/lib/vigil (mount a volume there) and
# its token in /etc/vigil/token (made on first start by vigil-entrypoint
# when missing). No VOLUME line: it would leave an anonymous volume behind
# every worker container.

# ---------------------------------------------------------------- build
FROM debian:bookworm AS build
ARG DEBIAN_FRONTEND=noninteractive
# The build packages of deploy/install-deps.sh, less those only the tests,
# benchmarks and browser tests need. apt's downloads stay in a build cache,
# not in a layer (a stock debian image deletes them after each install).
# One cache per stage (id=), as the stages may run at once (--jobs 2) and
# apt does not wait for another's lock; and no sharing=locked: buildah
# 1.28 hangs on the next locked RUN once apt has deleted buildah's lock
# file from /var/lib/apt/lists.
RUN --mount=type=cache,id=vigil-build-apt-cache,target=/var/cache/apt \
    --mount=type=cache,id=vigil-build-apt-lists,target=/var/lib/apt/lists \
    rm -f /etc/apt/apt.conf.d/docker-clean \
 && apt-get update -q \
 && apt-get install -y -q --no-install-recommends \
      build-essential cmake pkg-config ccache \
      libyaml-cpp-dev libpng-dev nlohmann-json3-dev libcli11-dev libboost-math-dev \
      libgrpc++-dev libprotobuf-dev protobuf-compiler protobuf-compiler-grpc \
      libspdlog-dev libsqlite3-dev libssl-dev libboost1.74-dev zlib1g-dev

# Where the sources are compiled. The container test passes the host
# checkout's own path (with deploy/build.sh's flags), so that compiler
# commands equal the host build's and the host's ccache can answer them.
# The COPY layers always go to /usr/src/vigil and the RUN below moves them:
# buildah keys a WORKDIR or COPY layer on the instruction's text, not on the
# ARG's value, so "WORKDIR ${VIGIL_SRC_DIR}" reused a layer built for another
# path and left the sources somewhere else (a RUN is keyed on the values).
ARG VIGIL_SRC_DIR=/usr/src/vigil
ARG VIGIL_WERROR=ON
ARG VIGIL_JOBS=
WORKDIR /usr/src/vigil
# Only what the three programs are built from (.dockerignore keeps the rest
# out of the context), so a change to tests/ or docs/ keeps this layer.
COPY CMakeLists.txt ./
COPY proto proto/
COPY core core/
COPY report report/
COPY catalog catalog/
COPY db db/
COPY client client/
COPY worker worker/
COPY server server/
COPY web web/
COPY maps maps/
COPY presets presets/
# ccache: a build cache mount, or, when the builder mounts a ccache folder at
# /ccache-host (podman build --volume DIR:/ccache-host), that one.
RUN --mount=type=cache,id=vigil-ccache,target=/root/.cache/ccache \
    if [ -d /ccache-host ]; then export CCACHE_DIR=/ccache-host; fi \
 && if [ "$VIGIL_SRC_DIR" != /usr/src/vigil ]; then \
      mkdir -p "$VIGIL_SRC_DIR" && cp -a . "$VIGIL_SRC_DIR"/ && cd "$VIGIL_SRC_DIR"; fi \
 && export CCACHE_STATSLOG=/tmp/ccache-stats.log \
 && export CCACHE_BASEDIR="$(dirname "$VIGIL_SRC_DIR")" \
 && cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DVIGIL_WERROR=${VIGIL_WERROR} \
      -DVIGIL_BUILD_TESTS=OFF -DVIGIL_BUILD_BENCH=OFF \
      -DVIGIL_BUILTIN_MAPS_DIR=/usr/local/share/vigil/maps >/dev/null \
 && cmake --build build -j "${VIGIL_JOBS:-$(nproc)}" --target vigild vigil-worker vigil \
 && { ccache --show-log-stats | grep -E '^ *(Hits|Misses)' || true; } \
 && DESTDIR=/out cmake --install build --prefix /usr/local --strip \
 && mkdir -p /out/usr/local/share/vigil/maps \
 && cp -r maps/office maps/*.json /out/usr/local/share/vigil/maps/

# ---------------------------------------------------------------- runtime
FROM debian:bookworm
ARG DEBIAN_FRONTEND=noninteractive
# The shared libraries the three programs link (ldd), and curl for the
# healthcheck and the README's REST examples.
RUN --mount=type=cache,id=vigil-runtime-apt-cache,target=/var/cache/apt \
    --mount=type=cache,id=vigil-runtime-apt-lists,target=/var/lib/apt/lists \
    rm -f /etc/apt/apt.conf.d/docker-clean \
 && apt-get update -q \
 && apt-get install -y -q --no-install-recommends \
      libgrpc++1.51 libprotobuf32 libyaml-cpp0.7 libpng16-16 libsqlite3-0 \
      libspdlog1.10 libfmt9 libssl3 ca-certificates curl \
 && groupadd --system --gid 10001 vigil \
 && useradd --system --uid 10001 --gid vigil --home-dir /var/lib/vigil --no-create-home \
      --shell /usr/sbin/nologin vigil \
 && install -d -o vigil -g vigil -m 750 /var/lib/vigil \
 && install -d -o vigil -g vigil -m 750 /etc/vigil \
 && install -d -m 755 /maps
COPY --from=build /out/usr/local/ /usr/local/
COPY deploy/container-entrypoint.sh /usr/local/bin/vigil-entrypoint
# Fails the build when a library is missing.
RUN chmod 755 /usr/local/bin/vigil-entrypoint \
 && ! ldd /usr/local/bin/vigild /usr/local/bin/vigil-worker /usr/local/bin/vigil | grep 'not found' \
 && vigild --help >/dev/null && vigil-worker --version && vigil --help >/dev/null

ENV VIGIL_TOKEN_FILE=/etc/vigil/token
EXPOSE 50051 8080
USER vigil
WORKDIR /var/lib/vigil
ENTRYPOINT ["vigil-entrypoint"]
# 0.0.0.0 inside the container; the token makes that safe. Publish the
# ports on 127.0.0.1 (docker-compose.yml does) unless you mean otherwise.
CMD ["vigild", "--db", "/var/lib/vigil/vigil.db", "--maps", "/maps", "--listen", "0.0.0.0:50051", "--http-listen", "0.0.0.0:8080"]
