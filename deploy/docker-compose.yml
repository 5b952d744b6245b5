# vigil in containers: vigild (gRPC, REST/JSON and the web page; its SQLite
# file on the named volume vigil-data) and scalable workers. From deploy/:
#
#   mkdir -p ../var/compose                              # the token's folder (yours)
#   docker compose up -d --build --scale worker=4        # podman-compose: export VIGIL_WORKERS=4; podman-compose up -d
#   export VIGIL_SERVER=127.0.0.1:50051 VIGIL_TOKEN_FILE=../var/compose/token
#   ../build/client/vigil submit --preset demo --watch   # or: docker compose exec vigild vigil list
#   docker compose down                                  # the database stays on the volume
#
# Settings (environment variables of the compose command, all optional):
#   VIGIL_GRPC_PORT / VIGIL_HTTP_PORT  host ports, on 127.0.0.1 only (50051 / 8080)
#   VIGIL_TOKEN_DIR       host folder of the token file `token` (../var/compose),
#                         made on vigild's first start, read by the host's CLI
#   VIGIL_MAPS_DIR        host folder of patrolling_sim's maps, mounted read-only
#                         at /maps in vigild's container (../../shared/maps/patrolling_sim);
#                         workers fetch maps from vigild
#   VIGIL_WORKERS         workers started by `up` (2); `--scale worker=N` overrides
#                         (docker compose; podman-compose 1.0.3 ignores --scale)
#   VIGIL_WORKER_THREADS  trials each worker runs at once (1)
#   VIGIL_LEASE_MS        vigild's --lease-ms: how soon a dead worker's trials return (30000)
#   VIGIL_IMAGE           the image (localhost/vigil:latest, built by `build:`)

services:
  vigild:
    build:
      context: ..
      dockerfile: deploy/Dockerfile
    image: ${VIGIL_IMAGE:-localhost/vigil:latest}
    # Started as root only so that the entrypoint can make the token in the
    # host folder whoever owns it; vigild itself runs as the user vigil.
    user: "0:0"
    command:
      - vigild
      - --db=/var/lib/vigil/vigil.db
      - --listen=0.0.0.0:50051
      - --http-listen=0.0.0.0:8080
      - --maps=/maps
      - --lease-ms=${VIGIL_LEASE_MS:-30000}
    environment:
      VIGIL_TOKEN_FILE: /etc/vigil/token
      VIGIL_SERVER: 127.0.0.1:50051   # for `docker compose exec vigild vigil ...`
    volumes:
      - vigil-data:/var/lib/vigil
      - ${VIGIL_TOKEN_DIR:-../var/compose}:/etc/vigil
      - ${VIGIL_MAPS_DIR:-../../shared/maps/patrolling_sim}:/maps:ro
    ports:
      - "127.0.0.1:${VIGIL_GRPC_PORT:-50051}:50051"
      - "127.0.0.1:${VIGIL_HTTP_PORT:-8080}:8080"
    healthcheck:
      # GET /healthz needs no token.
      test: ["CMD-SHELL", "curl -fsS -o /dev/null http://127.0.0.1:8080/healthz"]
      interval: 10s
      timeout: 5s
      retries: 3
      start_period: 5s
    restart: unless-stopped
    stop_grace_period: 15s
    cap_drop: [ALL]
    cap_add: [CHOWN, DAC_OVERRIDE, FOWNER, SETUID, SETGID]

  worker:
    image: ${VIGIL_IMAGE:-localhost/vigil:latest}
    command:
      - vigil-worker
      - --server=vigild:50051
      - --threads=${VIGIL_WORKER_THREADS:-1}
      - --cache-dir=/var/lib/vigil/worker-maps
    environment:
      VIGIL_TOKEN_FILE: /etc/vigil/token
    # Workers need only the server and the token: they fetch each map from
    # vigild (checked by its sha256) and keep it in --cache-dir, which
    # lives as long as the container (a restart keeps it).
    volumes:
      - ${VIGIL_TOKEN_DIR:-../var/compose}:/etc/vigil:ro
    depends_on:
      vigild:
        condition: service_healthy
    deploy:
      replicas: ${VIGIL_WORKERS:-2}
    restart: unless-stopped
    # SIGTERM: a worker finishes or releases the trials it holds.
    stop_grace_period: 30s
    cap_drop: [ALL]
    security_opt: [no-new-privileges]

volumes:
  vigil-data:
