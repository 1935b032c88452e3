# The three toonstyle services plus the shared data volume (the model
# service's datasets and models, the renderer's stored characters).
#   docker compose up                     # services only
#   docker compose --profile test up --exit-code-from demo   # + end-to-end demo
# Services use host networking on loopback with fixed ports (see
# shared/docs/containers.md: the default bridge is not used here).
x-service: &service
  image: localhost/toonstyle:latest
  build:
    context: .
    dockerfile: deploy/Dockerfile
    args:
      BASE_IMAGE: ${TOONSTYLE_BASE_IMAGE:-debian:bookworm-slim}
  network_mode: host
  init: true
  restart: "no"
  stop_grace_period: 10s

services:
  extractor:
    <<: *service
    command: ["toonstyle-extractor", "--address=127.0.0.1:${TOONSTYLE_EXTRACTOR_PORT:-50051}"]
  model:
    <<: *service
    command: ["toonstyle-model", "--address=127.0.0.1:${TOONSTYLE_MODEL_PORT:-50052}",
              "--data_dir=/data"]
    volumes:
      - toonstyle-data:/data
  renderer:
    <<: *service
    command: ["toonstyle-renderer", "--address=127.0.0.1:${TOONSTYLE_RENDERER_PORT:-50053}",
              "--data_dir=/data"]
    volumes:
      - toonstyle-data:/data   # stored characters in /data/characters
  demo:
    <<: *service
    profiles: ["test"]
    depends_on: [extractor, model, renderer]
    environment:
      TOONSTYLE_EXTRACTOR: 127.0.0.1:${TOONSTYLE_EXTRACTOR_PORT:-50051}
      TOONSTYLE_MODEL: 127.0.0.1:${TOONSTYLE_MODEL_PORT:-50052}
      TOONSTYLE_RENDERER: 127.0.0.1:${TOONSTYLE_RENDERER_PORT:-50053}
    command: ["toonstyle", "demo", "--quick", "--out", "/out", "--wait", "60"]
    volumes:
      - toonstyle-out:/out

volumes:
  toonstyle-data:
  toonstyle-out:
