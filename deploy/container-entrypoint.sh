#!/bin/sh
# vigil-entrypoint: the container image's entrypoint (deploy/Dockerfile).
#
#   vigil-entrypoint vigild ARGS...        the server (the image's default)
#   vigil-entrypoint vigil-worker ARGS...  a worker
#   vigil-entrypoint vigil ARGS...         the command line (or any command)
#   vigil-entrypoint --flag ...            vigild with these flags
#
# The command always runs as the unprivileged user vigil. Started as root,
# this script does the two things that need root, then drops to vigil with
# setpriv before exec'ing the command:
#   - vigild, $VIGIL_TOKEN_FILE missing: makes the token (24 random bytes,
#     hex), owned by the owner of its folder and readable by group vigil
#     (mode 640). With the folder bind-mounted from the host (as
#     docker-compose.yml does), the host user who owns it reads the token
#     and vigild and the workers read it through their group.
#   - vigild, the token present but unreadable by vigil: gives group vigil
#     read access to it.
#   - vigild, /var/lib/vigil (the database's folder, a volume) not owned by
#     vigil: makes it vigil's.
# Started as vigil (the image's USER), it makes the token only where vigil
# may write, i.e. /etc/vigil of the image or a folder vigil owns.
#
# vigil-worker with $VIGIL_TOKEN_FILE set waits until the file exists
# (at most $VIGIL_TOKEN_WAIT seconds, default 120): vigild makes it on its
# first start, and a worker may be started first.
set -eu

[ $# -eq 0 ] && set -- vigild
case "$1" in -*) set -- vigild "$@" ;; esac

say() { echo "vigil-entrypoint: $*" >&2; }
root=false
[ "$(id -u)" -eq 0 ] && root=true
token="${VIGIL_TOKEN_FILE:-}"

case "$(basename "$1")" in
vigild)
  if $root && [ -d /var/lib/vigil ] && [ "$(stat -c %U /var/lib/vigil)" != vigil ]; then
    chown vigil:vigil /var/lib/vigil
  fi
  if [ -n "$token" ]; then
    dir=$(dirname "$token")
    if [ ! -s "$token" ]; then
      mkdir -p "$dir"
      tmp="$dir/.token.$$"
      if ! (umask 077 && od -An -tx1 -N24 /dev/urandom | tr -d ' \n' > "$tmp"); then
        say "cannot write a token in $dir (as $(id -un)); make the folder writable by uid $(id -u vigil) or start as root"
        exit 1
      fi
      if $root; then
        chown "$(stat -c %u "$dir")":vigil "$tmp"
        chmod 640 "$tmp"
      fi
      mv "$tmp" "$token"
      say "made a new token in $token"
    elif $root && ! setpriv --reuid=vigil --regid=vigil --clear-groups test -r "$token"; then
      chgrp vigil "$token"
      chmod g+r "$token"
      say "gave group vigil read access to $token"
    fi
  fi
  ;;
vigil-worker)
  if [ -n "$token" ] && [ ! -s "$token" ]; then
    say "waiting for the token file $token (vigild makes it on its first start)"
    waited=0
    limit=$(( ${VIGIL_TOKEN_WAIT:-120} * 10 ))
    while [ ! -s "$token" ]; do
      if [ "$waited" -ge "$limit" ]; then
        say "no token file $token after ${VIGIL_TOKEN_WAIT:-120} s"
        exit 1
      fi
      sleep 0.1
      waited=$((waited + 1))
    done
  fi
  ;;
esac

if $root; then
  exec setpriv --reuid=vigil --regid=vigil --clear-groups --no-new-privs -- "$@"
fi
exec "$@"
