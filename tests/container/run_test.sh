#!/usr/bin/env bash
# The container deployment, for real (CTest: container_deploy_test).
#
#   bash tests/container/run_test.sh REPO_DIR SHARED_MAPS_DIR VIGIL_CLI
#
# 1. Installs podman, podman-compose, runc, debootstrap and docker-compose
#    (Debian packages; idempotent) and checks that `docker-compose config`
#    accepts deploy/docker-compose.yml.
# 2. No image registry is reachable here, so the base image debian:bookworm
#    is made locally: `debootstrap --variant=minbase bookworm` from Debian's
#    archive, with the apt sources of Docker's debian:bookworm, imported
#    with `podman import`. The root is kept as a tarball in
#    $VIGIL_CONTAINER_CACHE (/var/cache/vigil-container) and podman's image
#    store keeps the image and the build's layers between runs.
# 3. Builds deploy/Dockerfile (layers cached; ccache shared with the host's
#    build, see below).
# 4. podman-compose up: vigild and 2 workers; waits for the healthcheck.
#    Submits the demo preset from the host's CLI with the token the first
#    start made, kills a worker container while the sweep runs, waits for
#    the sweep to be done (the workers fetch Cumberland from vigild) and
#    compares its export with `vigil sweep run --preset demo` on the host,
#    row for row.
# 5. `podman-compose restart vigild` while a second sweep runs: the
#    container comes back at another address under the same name, and the
#    workers find it and claim again (within 15 s, a condition's deadline;
#    the time they took is logged), and the sweep finishes.
# 6. down, then up again with VIGIL_WORKERS=3 (podman-compose's --scale):
#    3 workers; the first sweep is still done, its export identical.
# 7. `down -v` and the README's `podman network rm`: no container, volume
#    or network of the project is left.
# The health state is podman's own (`podman healthcheck run`, as there is
# no systemd here to run it on a timer) and GET /healthz from the host.
# Everything it started is removed at the end (containers, network,
# volume, token); the images stay as the next run's cache.
#
# A container that cannot start here fails the test with podman's message;
# nothing is skipped. Waits are on conditions, each with a deadline.
#
# Environment: VIGIL_CONTAINER_CACHE (the debootstrap tarball's folder),
# VIGIL_CONTAINER_CCACHE (the ccache folder mounted into the build; default
# the host's own, so a build the host has just compiled is mostly cache
# hits; "none" for none), VIGIL_CONTAINER_REFRESH_BASE=1 (debootstrap anew).
set -euo pipefail

if [ $# -ne 3 ]; then
  echo "usage: $0 REPO_DIR SHARED_MAPS_DIR VIGIL_CLI" >&2
  exit 2
fi
repo=$(cd "$1" && pwd)
maps=$(cd "$2" && pwd)
cli=$(readlink -f "$3")
compose_file="$repo/deploy/docker-compose.yml"
cache="${VIGIL_CONTAINER_CACHE:-/var/cache/vigil-container}"
project="vigiltest"
image="localhost/vigil:test"
t0=$(date +%s)

log() { printf '[container-test %4ds] %s\n' "$(( $(date +%s) - t0 ))" "$*"; }
fail() { log "FAIL: $*"; exit 1; }

[ -x "$cli" ] || fail "no CLI at $cli"
[ -f "$maps/cumberland/cumberland.yaml" ] || fail "no patrolling_sim maps in $maps"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"

# ------------------------------------------------------------ packages
# podman's networks (CNI) need the plugins, dnsname for service names
# (workers reach "vigild"), iptables for published ports.
packages=(podman podman-compose runc conmon debootstrap docker-compose
          containernetworking-plugins golang-github-containernetworking-plugin-dnsname iptables)
missing=()
for p in "${packages[@]}"; do
  [ "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null)" = "install ok installed" ] || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  log "installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q >/dev/null
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null
fi

# runc, not crun, and ulimits within this machine's hard limits.
export CONTAINERS_CONF="$repo/deploy/containers.conf"
podman() { $SUDO env CONTAINERS_CONF="$CONTAINERS_CONF" podman "$@"; }
pcompose() {
  $SUDO env CONTAINERS_CONF="$CONTAINERS_CONF" VIGIL_IMAGE="$image" \
    VIGIL_GRPC_PORT="$grpc_port" VIGIL_HTTP_PORT="$http_port" VIGIL_TOKEN_DIR="$work/token" \
    VIGIL_MAPS_DIR="$maps" VIGIL_WORKERS="$workers" VIGIL_WORKER_THREADS=1 VIGIL_LEASE_MS=10000 \
    podman-compose -p "$project" -f "$compose_file" "$@"
}

log "docker-compose config (parse only)"
docker-compose -f "$compose_file" config -q || fail "docker-compose rejects $compose_file"

# ------------------------------------------------------------ cleanup
work=$(mktemp -d /tmp/vigil-container-test.XXXXXX)
chmod 755 "$work"
grpc_port="" http_port="" workers=2
remove_all() {
  # Containers, pod, network and volume of the test's project, however far it got.
  local ids
  ids=$(podman ps -aq --filter "label=io.podman.compose.project=$project" 2>/dev/null || true)
  # shellcheck disable=SC2086
  [ -z "$ids" ] || podman rm -f -t 2 $ids >/dev/null 2>&1 || true
  podman network rm -f "${project}_default" >/dev/null 2>&1 || true
  podman volume rm -f "${project}_vigil-data" >/dev/null 2>&1 || true
}
cleanup() {
  local rc=$?
  if [ $rc -ne 0 ] && [ -n "$grpc_port" ]; then
    log "logs of the test's containers:"
    for c in $(podman ps -a --format '{{.Names}}' --filter "label=io.podman.compose.project=$project" 2>/dev/null); do
      echo "----- $c"; podman logs --tail 30 "$c" 2>&1 || true
    done
  fi
  [ -n "$grpc_port" ] && pcompose down >/dev/null 2>&1 || true
  remove_all
  $SUDO rm -rf "$work"
  left=$(podman ps -aq --filter "label=io.podman.compose.project=$project" 2>/dev/null || true)
  [ -z "$left" ] || echo "container-test: containers left behind: $left" >&2
  exit $rc
}
trap cleanup EXIT
trap 'exit 130' INT TERM
remove_all   # a previous run that was killed

# ------------------------------------------------------------ base image
base=docker.io/library/debian:bookworm
tarball="$cache/debian-bookworm-minbase.tar"
if [ "${VIGIL_CONTAINER_REFRESH_BASE:-}" = 1 ]; then
  $SUDO rm -f "$tarball"
  podman rmi -f "$base" >/dev/null 2>&1 || true
fi
if ! podman image exists "$base"; then
  if [ ! -s "$tarball" ]; then
    log "debootstrap --variant=minbase bookworm (once; kept in $tarball)"
    $SUDO mkdir -p "$cache"
    rootfs="$cache/rootfs.tmp"
    $SUDO rm -rf "$rootfs"
    $SUDO debootstrap --variant=minbase bookworm "$rootfs" http://deb.debian.org/debian >"$work/debootstrap.log" 2>&1 ||
      { tail -20 "$work/debootstrap.log"; fail "debootstrap failed"; }
    # The apt sources of Docker's debian:bookworm (updates and security too),
    # no downloaded packages, no apt lists.
    $SUDO rm -f "$rootfs/etc/apt/sources.list"
    $SUDO tee "$rootfs/etc/apt/sources.list.d/debian.sources" >/dev/null <<'EOF'
Types: deb
URIs: http://deb.debian.org/debian
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: http://deb.debian.org/debian-security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
    $SUDO find "$rootfs/var/cache/apt/archives" "$rootfs/var/lib/apt/lists" -type f -delete
    $SUDO tar -C "$rootfs" -cf "$tarball.part" .
    $SUDO mv "$tarball.part" "$tarball"
    $SUDO rm -rf "$rootfs"
  fi
  log "podman import $tarball as $base"
  podman import --quiet "$tarball" "$base" >/dev/null
fi

log "a tiny container: podman run --rm $base true"
if ! out=$(podman run --rm "$base" true 2>&1); then
  fail "a container cannot start on this machine: $out"
fi

# ------------------------------------------------------------ image
ccache_dir="${VIGIL_CONTAINER_CCACHE:-}"
if [ -z "$ccache_dir" ] && command -v ccache >/dev/null; then
  ccache_dir=$(ccache -k cache_dir 2>/dev/null || true)
fi
build_args=(--network host -f "$repo/deploy/Dockerfile" --build-arg "VIGIL_SRC_DIR=$repo")
if [ -n "$ccache_dir" ] && [ "$ccache_dir" != none ]; then
  $SUDO mkdir -p "$ccache_dir"
  build_args+=(--volume "$ccache_dir:/ccache-host")
fi
image_ids() {
  for i in localhost/vigil-build:test "$image"; do podman image inspect --format '{{.Id}}' "$i" 2>/dev/null || true; done | tr '\n' ' '
}
old_ids=$(image_ids)
log "podman build $image"
# Both stages at once (the runtime stage's apt runs while the build stage
# compiles); then the build stage is tagged too (all cached), so its layers
# stay as the next run's cache.
podman build "${build_args[@]}" --jobs 2 -t "$image" "$repo" >"$work/build.log" 2>&1 ||
  { tail -40 "$work/build.log"; fail "podman build failed"; }
grep -E '^ *(Hits|Misses):' "$work/build.log" | sed 's/^ */    ccache of this build: /' || true
podman build "${build_args[@]}" --target build -t localhost/vigil-build:test "$repo" >>"$work/build.log" 2>&1 ||
  { tail -40 "$work/build.log"; fail "podman build --target build failed"; }
log "built"
# The previous build's images (built from other sources), not anything else on the machine.
new_ids=$(image_ids)
for old in $old_ids; do
  case " $new_ids " in *" $old "*) ;; *) podman rmi "$old" >/dev/null 2>&1 || true ;; esac
done
podman images --format '{{.Repository}}:{{.Tag}} {{.Size}}' | grep -E 'vigil|debian' | sed 's/^/    image: /'

# ------------------------------------------------------------ reference
log "reference: vigil sweep run --preset demo on the host"
"$cli" sweep run --preset demo --out "$work/reference.csv" --map-path "$maps" >"$work/reference.log" 2>&1 ||
  { cat "$work/reference.log"; fail "vigil sweep run failed"; }

# ------------------------------------------------------------ up
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
grpc_port=$(free_port)
http_port=$(free_port)
while [ "$http_port" = "$grpc_port" ]; do http_port=$(free_port); done
mkdir -p "$work/token"
export VIGIL_SERVER="127.0.0.1:$grpc_port" VIGIL_TOKEN_FILE="$work/token/token"
unset VIGIL_TOKEN VIGIL_TLS_CA VIGIL_MAP_PATH
vigild_ctr="${project}_vigild_1"

# wait_for SECONDS WHAT COMMAND...: runs COMMAND until it succeeds.
wait_for() {
  local limit=$1 what=$2 deadline=$(( $(date +%s) + $1 ))
  shift 2
  until "$@" >/dev/null 2>&1; do
    [ "$(date +%s)" -lt "$deadline" ] || fail "$what: not within $limit s"
    sleep 0.2
  done
}
healthy() {
  # podman runs healthchecks from systemd timers; with no systemd here the
  # test runs the container's own healthcheck (curl /healthz inside it).
  podman healthcheck run "$vigild_ctr" >/dev/null 2>&1 &&
    [ "$(podman inspect --format '{{.State.Health.Status}}' "$vigild_ctr")" = healthy ]
}
healthz() { curl -fsS -o /dev/null "http://127.0.0.1:$http_port/healthz"; }
now_ms() { date +%s%3N; }
rest() { curl -fsS -H "Authorization: Bearer $(cat "$VIGIL_TOKEN_FILE")" "http://127.0.0.1:$http_port$1"; }
connected_workers() {
  rest /api/v1/workers | python3 -c 'import json,sys; print(sum(w["connected"] for w in json.load(sys.stdin)["workers"]))'
}
workers_up() { [ "$(connected_workers)" -ge "$1" ]; }
# workers_since FIELD MS: how many workers vigild lists with FIELD
# (registered_unix_ms, last_heard_unix_ms) at MS or later.
workers_since() {
  rest /api/v1/workers | python3 -c "import json,sys; print(sum(w['$1'] >= $2 for w in json.load(sys.stdin)['workers']))"
}
workers_heard_since() { [ "$(workers_since last_heard_unix_ms "$2")" -ge "$1" ]; }
workers_registered_since() { [ "$(workers_since registered_unix_ms "$2")" -ge "$1" ]; }
status_field() { "$cli" status "$1" --format json | python3 -c "import json,sys; print(json.load(sys.stdin)['$2'])"; }
sweep_done() { [ "$(status_field "$1" state)" = done ]; }
sweep_started() { [ "$(status_field "$1" done)" -ge 1 ]; }
# up: podman-compose up with $workers workers (VIGIL_WORKERS); waits for
# vigild's health (from the host, and as podman reports it) and for each
# worker container to be running and registered with vigild.
up() {
  local since running
  since=$(now_ms)
  pcompose up -d --no-build >"$work/up.log" 2>&1 || { cat "$work/up.log"; fail "podman-compose up failed"; }
  wait_for 90 "GET /healthz from the host" healthz
  log "health as podman reports it before a check has run: $(podman inspect --format '{{.State.Health.Status}}' "$vigild_ctr")"
  wait_for 90 "vigild's healthcheck" healthy
  [ -s "$VIGIL_TOKEN_FILE" ] || fail "no token file $VIGIL_TOKEN_FILE after vigild's start"
  running=$(podman ps -q --filter "label=io.podman.compose.project=$project" \
              --filter label=com.docker.compose.service=worker --filter status=running | wc -l)
  [ "$running" -eq "$workers" ] || fail "VIGIL_WORKERS=$workers: $running worker containers running"
  wait_for 90 "$workers workers registered" workers_registered_since "$workers" "$since"
}

log "$(podman-compose version 2>/dev/null | grep -i 'podman-compose' | head -n 1)"
log "podman-compose up: vigild and 2 workers (gRPC 127.0.0.1:$grpc_port, REST 127.0.0.1:$http_port)"
up
ports=$(podman port "$vigild_ctr")
echo "$ports" | sed 's/^/    port: /'
grep -v -q -E -- '-> 127\.0\.0\.1:' <<<"$ports" && fail "a port is published beyond loopback: $ports"
for c in "$vigild_ctr" "${project}_worker_1" "${project}_worker_2"; do
  user=$(podman top "$c" user | awk 'NR==2 {print $1}')
  [ "$user" = vigil ] || fail "$c runs as '$user', not vigil"
done
log "token: $(stat -c '%U:%G %a' "$VIGIL_TOKEN_FILE") on the host; containers run as vigil"
# The image's web page and maps: the page on the REST port, the project's
# office map (built in) and Cumberland (the mounted folder) on vigild.
curl -fsS -o "$work/index.html" "http://127.0.0.1:$http_port/" && grep -q '<html' "$work/index.html" ||
  fail "no web page at http://127.0.0.1:$http_port/"
"$cli" maps >"$work/maps.txt" 2>&1 || { cat "$work/maps.txt"; fail "vigil maps"; }
grep -q office "$work/maps.txt" && grep -q cumberland "$work/maps.txt" ||
  { cat "$work/maps.txt"; fail "vigild lacks the office or cumberland map"; }

# Worker 2 is frozen while the sweep starts, so that worker 1 runs it
# alone. As soon as worker 1 holds trials it is frozen too (so the counts
# stand still), checked to be midway, and its process is killed (a crash,
# with the trials it holds). Then both are thawed: the restart policy
# brings worker 1 back, and the sweep finishes, the dead worker's leased
# trials included once their lease (10 s here) runs out.
# progress ID: "DONE LEASED TOTAL" from `vigil status ID` (one fast call).
progress() {
  local line
  line=$("$cli" status "$1") || return 1
  [[ "$line" =~ ([0-9]+)\ of\ ([0-9]+)\ done,\ ([0-9]+)\ leased ]] || return 1
  echo "${BASH_REMATCH[1]} ${BASH_REMATCH[3]} ${BASH_REMATCH[2]}"
}
w1="${project}_worker_1" w2="${project}_worker_2"
podman pause "$w2" >/dev/null
log "submit --preset demo from the host's CLI"
id=$("$cli" submit --preset demo | tail -n 1)
[[ "$id" =~ ^[0-9]+$ ]] || fail "submit printed '$id', not a sweep id"
deadline=$(( $(date +%s) + 120 ))
while read -r done_n leased_n total < <(progress "$id" || echo "0 0 0"); [ "$done_n" -eq 0 ] && [ "$leased_n" -eq 0 ]; do
  [ "$(date +%s)" -lt "$deadline" ] || fail "sweep $id: worker 1 claimed nothing within 120 s"
  sleep 0.02
done
podman pause "$w1" >/dev/null
read -r done_n leased_n total < <(progress "$id")
[ "$done_n" -lt "$total" ] || fail "the sweep ended before worker 1 could be stopped ($done_n/$total)"
pid=$(podman inspect --format '{{.State.Pid}}' "$w1")
$SUDO kill -KILL "$pid"
log "killed worker 1's process (container $w1) midway: $done_n/$total trials done, $leased_n leased"
podman unpause "$w1" >/dev/null 2>&1 || true   # it dies as it thaws
podman unpause "$w2" >/dev/null
restarted() { [ "$(podman inspect --format '{{.RestartCount}}' "$w1")" -ge 1 ] &&
              [ "$(podman inspect --format '{{.State.Status}}' "$w1")" = running ]; }
wait_for 60 "the restart policy restarting $w1" restarted
log "$w1 restarted by its restart policy"
wait_for 300 "sweep $id done" sweep_done "$id"
[ "$(status_field "$id" failed)" = 0 ] || fail "sweep $id has failed trials"
log "sweep $id done: $(status_field "$id" done)/$total, none failed"
# The workers have no maps of their own: they fetched Cumberland from vigild.
{ podman logs "$w1"; podman logs "$w2"; } >"$work/workers.log" 2>&1
grep -q 'map cumberland: fetched from vigild' "$work/workers.log" ||
  fail "no worker fetched cumberland from vigild"

# The one-line CLI inside the vigild container (README).
pcompose exec -T vigild vigil list >"$work/list.txt" 2>&1 || { cat "$work/list.txt"; fail "podman-compose exec vigild vigil list"; }
grep -q demo "$work/list.txt" || { cat "$work/list.txt"; fail "vigil list in the container does not show the sweep"; }

"$cli" export "$id" --out "$work/export1.csv" >/dev/null
same_rows() {
  # Same header; the same rows, in any order (export is in index order).
  [ "$(head -n 1 "$1")" = "$(head -n 1 "$2")" ] &&
    cmp -s <(tail -n +2 "$1" | LC_ALL=C sort) <(tail -n +2 "$2" | LC_ALL=C sort)
}
same_rows "$work/export1.csv" "$work/reference.csv" ||
  { diff <(LC_ALL=C sort "$work/export1.csv") <(LC_ALL=C sort "$work/reference.csv") | head -5; fail "the export differs from vigil sweep run"; }
log "export equals vigil sweep run --preset demo: $(( $(wc -l < "$work/export1.csv") - 1 )) rows$(cmp -s "$work/export1.csv" "$work/reference.csv" && echo ', byte for byte')"

# ------------------------------------------------------------ restart vigild
# A second sweep, long enough (1,680 trials of 20,000 steps, some 10-20 s)
# that vigild's restart falls in its middle. The restarted container gets another
# address under the name "vigild"; a worker looks the name up again and
# reconnects by itself. Measured: from vigild answering again (GET /healthz
# from the host) until every worker has been heard from, and until the
# sweep's count moves on.
cat >"$work/restart.json" <<'EOF'
{"name": "restart", "base_seed": 2, "repeats": 40,
 "maps": [{"map": "cumberland", "n": [6], "sources": ["open"]}],
 "grid": {"k": "all", "algorithm": ["pso", "hcpso", "ecoli"], "pm": [true, false]},
 "fixed": {"steps": 20000, "comm_range": 4}}
EOF
id2=$("$cli" submit "$work/restart.json" | tail -n 1)
[[ "$id2" =~ ^[0-9]+$ ]] || fail "submit printed '$id2', not a sweep id"
read -r _ _ total2 < <(progress "$id2")
done_at_least() { local d; read -r d _ _ < <(progress "$1") && [ "$d" -ge "$2" ]; }
wait_for 120 "sweep $id2 a fifth done" done_at_least "$id2" $(( total2 / 5 ))
ip_of() { podman inspect --format '{{range .NetworkSettings.Networks}}{{.IPAddress}}{{end}}' "$vigild_ctr"; }
ip_before=$(ip_of)
read -r done_before _ _ < <(progress "$id2")
pcompose restart vigild >"$work/restart.log" 2>&1 || { cat "$work/restart.log"; fail "podman-compose restart vigild"; }
wait_for 60 "vigild answering after its restart" healthz
answered=$(now_ms)
read -r done_answered _ _ < <(progress "$id2")
log "vigild restarted at $done_before/$total2 done (address $ip_before, now $(ip_of)); answering again at $done_answered done"
wait_for 15 "both workers heard from again after vigild's restart" workers_heard_since 2 "$answered"
heard=$(( $(now_ms) - answered ))
wait_for 15 "sweep $id2 moving on after vigild's restart" done_at_least "$id2" $(( done_answered + 1 ))
moved=$(( $(now_ms) - answered ))
log "after vigild answered again (GET /healthz): both workers heard from in $heard ms, the sweep moving on in $moved ms"
# The same from the containers' logs (one clock): from the restarted
# vigild's "listening" line to each worker's first claim that got through.
podman logs "$vigild_ctr" >"$work/vigild-restart.log" 2>&1
for w in "${project}_worker_1" "${project}_worker_2"; do
  podman logs "$w" >"$work/$w-restart.log" 2>&1
  python3 - "$work/vigild-restart.log" "$work/$w-restart.log" "$w" <<'EOF' || true
import datetime, re, sys
def stamp(line):
    m = re.match(r"\[(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d\.\d{3})\]", line)
    return datetime.datetime.strptime(m.group(1), "%Y-%m-%d %H:%M:%S.%f") if m else None
up = [stamp(l) for l in open(sys.argv[1]) if "vigild listening on" in l][-1]
claims = [stamp(l) for l in open(sys.argv[2]) if "ClaimTrials: succeeded after" in l]
later = [t for t in claims if t is not None and t >= up]
print("[container-test] %s: claimed again %d ms after the restarted vigild listened" %
      (sys.argv[3], (later[0] - up).total_seconds() * 1000) if later else
      "[container-test] %s: no claim retried after the restart in its log" % sys.argv[3])
EOF
done
wait_for 300 "sweep $id2 done" sweep_done "$id2"
[ "$(status_field "$id2" failed)" = 0 ] || fail "sweep $id2 has failed trials"
"$cli" export "$id2" --out "$work/export-restart.csv" >/dev/null
rows=$(tail -n +2 "$work/export-restart.csv" | wc -l)
[ "$rows" -eq "$total2" ] || fail "sweep $id2's export has $rows rows, not $total2"
log "sweep $id2 done across vigild's restart: $rows rows"

# ------------------------------------------------------------ down, up
log "podman-compose down"
pcompose down >"$work/down.log" 2>&1 || { cat "$work/down.log"; fail "podman-compose down failed"; }
[ -z "$(podman ps -aq --filter "label=io.podman.compose.project=$project")" ] || fail "containers left after down"
podman volume exists "${project}_vigil-data" || fail "the volume did not survive down"
workers=3
log "podman-compose up again, VIGIL_WORKERS=$workers"
up
[ "$(status_field "$id" state)" = done ] || fail "sweep $id is not done after down and up"
"$cli" export "$id" --out "$work/export2.csv" >/dev/null
cmp "$work/export1.csv" "$work/export2.csv" || fail "the export changed across down and up"
log "after down and up: sweep $id still done, export identical"

# ------------------------------------------------------------ down -v
# The README's lines: `down -v` drops the volume; podman-compose 1.0.3
# leaves the network, which `podman network rm` removes.
pcompose down -v >"$work/down.log" 2>&1 || { cat "$work/down.log"; fail "podman-compose down -v failed"; }
[ -z "$(podman ps -aq --filter "label=io.podman.compose.project=$project")" ] || fail "containers left after down -v"
podman volume exists "${project}_vigil-data" && fail "the volume is left after down -v"
if podman network exists "${project}_default"; then
  log "down -v left the network ${project}_default (as README says): podman network rm"
  podman network rm "${project}_default" >/dev/null || fail "podman network rm ${project}_default"
fi
podman network exists "${project}_default" && fail "the network ${project}_default is left"
log "after down -v and podman network rm: no container, volume or network of $project left"
log "passed in $(( $(date +%s) - t0 )) s"
echo "1 passed, 0 failed"
