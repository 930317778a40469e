# One image for every pogrl role; the command picks it:
#   docker run IMAGE router --listen tcp/0.0.0.0:7447
#   docker run IMAGE learner --config /config/run.yaml --connect tcp/router:7447 --run-dir /runs/run
# Build from the repository root:  docker build -f deploy/Dockerfile -t pogrl .
# CUDA build:  docker build -f deploy/Dockerfile --build-arg TORCH_INDEX_URL=https://download.pytorch.org/whl/cu128 .
ARG PYTHON_VERSION=3.11
FROM python:${PYTHON_VERSION}-slim

# The CPU build of torch by default (the version is pinned in constraints.txt); another index for CUDA.
ARG TORCH_INDEX_URL=https://download.pytorch.org/whl/cpu

ENV PYTHONUNBUFFERED=1 \
    PYTHONDONTWRITEBYTECODE=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

RUN groupadd --system --gid 10001 pogrl \
 && useradd --system --uid 10001 --gid pogrl --home-dir /home/pogrl --create-home pogrl \
 && mkdir -p /runs /config \
 && chown pogrl:pogrl /runs

WORKDIR /opt/pogrl
COPY constraints.txt pyproject.toml README.md ./
COPY pogrl ./pogrl
RUN pip install --extra-index-url "${TORCH_INDEX_URL}" -c constraints.txt . \
 && pip check
COPY deploy/entrypoint.sh /usr/local/bin/pogrl-entrypoint
COPY deploy/healthcheck.sh /usr/local/bin/pogrl-healthcheck
RUN chmod 0755 /usr/local/bin/pogrl-entrypoint /usr/local/bin/pogrl-healthcheck

USER pogrl
WORKDIR /home/pogrl
VOLUME ["/runs"]
EXPOSE 7447 8000

# Per role (see docs/deploy.md, "Health checks"): the api answers /healthz; the router accepts a Zenoh
# session; scheduler, learner and actors show their liveliness token through the router.
HEALTHCHECK --interval=15s --timeout=20s --start-period=60s --retries=3 CMD ["pogrl-healthcheck"]

ENTRYPOINT ["pogrl-entrypoint"]
CMD ["--help"]
