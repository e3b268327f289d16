# navrl image: Debian 12 with the packages of deploy/install-deps.sh (the same script CI
# runs), navrl built in a builder stage, and a non-root runtime user.
#   docker build -f docker/Dockerfile -t navrl .
#   docker run --rm navrl --help
#   docker compose -f docker/compose.yaml up --scale actor=N   (docker/compose.yaml)
# Run directories go to /runs: mount a volume there (compose does).
FROM debian:bookworm AS builder
COPY deploy/install-deps.sh /tmp/install-deps.sh
RUN bash /tmp/install-deps.sh && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . /src
RUN NAVRL_SKIP_DEPS=1 NAVRL_BUILD_TESTS=OFF NAVRL_BUILD_DIR=/src/build bash deploy/build.sh \
 && cmake --install /src/build --prefix /opt/navrl

FROM debian:bookworm AS runtime
# The runtime needs the same shared libraries (Fast DDS, libtorch, OpenCV, ...); using the
# one install script keeps the two stages and CI from drifting apart.
COPY deploy/install-deps.sh /tmp/install-deps.sh
RUN bash /tmp/install-deps.sh && rm -rf /var/lib/apt/lists/* /tmp/install-deps.sh
COPY --from=builder /opt/navrl /opt/navrl
RUN useradd --create-home --uid 1000 navrl && mkdir -p /runs && chown navrl:navrl /runs
USER navrl
WORKDIR /runs
ENV PATH=/opt/navrl/bin:$PATH
ENTRYPOINT ["navrl"]
CMD ["--help"]
