# dpbench for the Kubernetes templates (deploy/kubernetes/README.md): build the release binary, then a
# slim image with it, python3 and numpy (for Python submissions), the repository's controllers,
# examples, Python client, scenarios and deploy/ scripts. Build from the repository root:
#   docker build -f deploy/kubernetes/Dockerfile --build-arg DPBENCH_GIT_COMMIT=$(git rev-parse HEAD) -t dpbench .
FROM rust:1-bookworm AS build
ARG DPBENCH_GIT_COMMIT=unknown
ENV DPBENCH_GIT_COMMIT=${DPBENCH_GIT_COMMIT}
WORKDIR /src
COPY . .
RUN cargo build --release --locked --bin dpbench

FROM debian:bookworm-slim
RUN apt-get update && apt-get install -y --no-install-recommends python3 python3-numpy ca-certificates \
    && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/target/release/dpbench /usr/local/bin/dpbench
WORKDIR /dpbench
COPY controllers controllers
COPY examples examples
COPY scenarios scenarios
COPY deploy deploy
# the Python client of the example submissions (their controller.toml puts it on PYTHONPATH by a
# relative path, so it sits where it does in the repository)
COPY python python
ENTRYPOINT []
