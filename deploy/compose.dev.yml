# Development override: the services run the source tree instead of the installed package.
#   docker compose -f deploy/compose.yml -f deploy/compose.dev.yml up --build
# PYTHONPATH puts /src before site-packages, so an edit in pogrl/ takes effect on a restart
# (docker compose restart learner) without rebuilding the image.
x-dev: &dev
  environment:
    PYTHONPATH: /src
  volumes:
    - ./run.yaml:/config/run.yaml:ro
    - ../pogrl:/src/pogrl:ro

services:
  router:
    <<: *dev
  scheduler:
    <<: *dev
    volumes:
      - ./run.yaml:/config/run.yaml:ro
      - ../pogrl:/src/pogrl:ro
      - runs:/runs
  api:
    <<: *dev
  learner:
    <<: *dev
    volumes:
      - ./run.yaml:/config/run.yaml:ro
      - ../pogrl:/src/pogrl:ro
      - runs:/runs
  actor:
    <<: *dev
