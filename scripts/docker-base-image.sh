#!/usr/bin/env bash
# Makes sure the base image of docker/Dockerfile (debian:bookworm-slim) exists in the local
# Docker engine, in this order:
#   1. already present            -> nothing to do;
#   2. a registry is reachable    -> the normal `docker pull` (bounded by a timeout);
#   3. otherwise                  -> build it here: `debootstrap --variant=minbase bookworm` from
#                                    the Debian mirror this machine's apt uses, trimmed like the
#                                    official slim image, then `docker import`.
# The imported image is a plain Debian bookworm root file system, so the Dockerfiles do not need
# to know which of the three paths produced it.
#
# Usage: scripts/docker-base-image.sh [--force-bootstrap] [IMAGE]
#   IMAGE              default debian:bookworm-slim (only bookworm images can be bootstrapped)
#   --force-bootstrap  skip 1 and 2 and rebuild with debootstrap (replaces the local tag)
# Environment: LANDER_DEBIAN_MIRROR (default: the mirror in /etc/apt/sources.list*),
#   LANDER_PULL_TIMEOUT seconds (default 60).
# Needs root (debootstrap) and a running Docker engine.
set -euo pipefail

image="debian:bookworm-slim"
force=0
for arg in "$@"; do
  case "$arg" in
    --force-bootstrap) force=1 ;;
    -h | --help) sed -n '2,18p' "$0"; exit 0 ;;
    -*) echo "docker-base-image: unknown flag $arg" >&2; exit 2 ;;
    *) image="$arg" ;;
  esac
done
log() { echo "docker-base-image: $*" >&2; }

if ! docker info >/dev/null 2>&1; then
  log "no Docker engine reachable (is dockerd running?)"
  exit 1
fi

if ((force == 0)); then
  if docker image inspect "$image" >/dev/null 2>&1; then
    log "$image present"
    exit 0
  fi
  log "pulling $image (timeout ${LANDER_PULL_TIMEOUT:-60}s)"
  if timeout "${LANDER_PULL_TIMEOUT:-60}" docker pull -q "$image" >/dev/null 2>&1; then
    log "pulled $image"
    exit 0
  fi
  log "pull failed: no registry reachable; bootstrapping $image with debootstrap"
fi

if [[ "$image" != *bookworm* ]]; then
  log "can only bootstrap Debian bookworm images, not $image"
  exit 1
fi
if [[ $(id -u) -ne 0 ]]; then
  log "debootstrap needs root"
  exit 1
fi
command -v debootstrap >/dev/null || { log "debootstrap not installed (scripts/install-deps.sh)"; exit 1; }

# The mirror apt on this machine is known to reach: the first URI of a bookworm suite that
# is not the security archive, in either the one-line or the deb822 format.
host_mirror() {
  local files=(/etc/apt/sources.list /etc/apt/sources.list.d/*.list /etc/apt/sources.list.d/*.sources)
  local f
  for f in "${files[@]}"; do
    [[ -r "$f" ]] || continue
    if [[ "$f" == *.sources ]]; then
      awk 'BEGIN{RS=""} /Suites:[^\n]*bookworm( |$|-updates|\n)/ && !/debian-security/ {
             if (match($0, /URIs:[ \t]*[^ \t\n]+/)) { s = substr($0, RSTART, RLENGTH); sub(/URIs:[ \t]*/, "", s); print s; exit } }' "$f"
    else
      awk '$1 == "deb" && $0 ~ / bookworm / && $0 !~ /security/ {
             for (i = 2; i <= NF; i++) if ($i ~ /^[a-z]+:\/\//) { print $i; exit } }' "$f"
    fi
  done | head -n1
}
host_security() {
  cat /etc/apt/sources.list /etc/apt/sources.list.d/*.list /etc/apt/sources.list.d/*.sources 2>/dev/null |
    sed 's/#.*//' | grep -oE 'https?://[^ ]*debian-security' | head -n1 || true
}
mirror="${LANDER_DEBIAN_MIRROR:-$(host_mirror)}"
mirror="${mirror:-http://deb.debian.org/debian}"
security="$(host_security)"
log "mirror $mirror${security:+, security $security}"

root="$(mktemp -d /tmp/lander-rootfs.XXXXXX)"
trap 'rm -rf "$root"' EXIT
start=$SECONDS
if ! debootstrap --variant=minbase bookworm "$root" "$mirror" >"$root.log" 2>&1; then
  log "debootstrap failed; last lines of its log:"
  tail -n 20 "$root.log" >&2
  [[ -f "$root/debootstrap/debootstrap.log" ]] && tail -n 20 "$root/debootstrap/debootstrap.log" >&2
  rm -f "$root.log"
  exit 1
fi
rm -f "$root.log"
log "debootstrap done in $((SECONDS - start))s"

# The same apt sources the host uses, so `apt-get` inside builds goes where the host's goes.
{
  echo "Types: deb"
  echo "URIs: $mirror"
  echo "Suites: bookworm bookworm-updates"
  echo "Components: main"
  echo "Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg"
  if [[ -n "$security" ]]; then
    echo
    echo "Types: deb"
    echo "URIs: $security"
    echo "Suites: bookworm-security"
    echo "Components: main"
    echo "Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg"
  fi
} >"$root/etc/apt/sources.list.d/debian.sources"
rm -f "$root/etc/apt/sources.list"

# Slim: packages installed later leave out documentation and translations, and apt keeps
# neither downloaded .debs nor recommends (the same choices the official slim image makes).
cat >"$root/etc/dpkg/dpkg.cfg.d/lander-slim" <<'EOF'
path-exclude /usr/share/doc/*
path-include /usr/share/doc/*/copyright
path-exclude /usr/share/man/*
path-exclude /usr/share/info/*
path-exclude /usr/share/locale/*
path-include /usr/share/locale/locale.alias
path-exclude /usr/share/lintian/*
EOF
cat >"$root/etc/apt/apt.conf.d/lander-slim" <<'EOF'
APT::Install-Recommends "false";
APT::Install-Suggests "false";
Acquire::Languages "none";
DPkg::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb || true"; };
EOF
find "$root/usr/share/doc" -mindepth 1 -not -name copyright -not -type d -delete 2>/dev/null || true
rm -rf "$root"/usr/share/man/* "$root"/usr/share/info/* "$root"/var/cache/apt/*.bin \
  "$root"/var/cache/apt/archives/*.deb "$root"/var/lib/apt/lists/* "$root"/var/log/*.log \
  "$root"/debootstrap
find "$root/usr/share/locale" -mindepth 1 -maxdepth 1 -not -name locale.alias -exec rm -rf {} + 2>/dev/null || true
: >"$root/etc/hostname"
: >"$root/etc/resolv.conf"   # the engine bind-mounts its own at run time

tar --numeric-owner -C "$root" -c . |
  docker import \
    --change 'CMD ["bash"]' \
    --change 'ENV PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin' \
    --change 'LABEL org.lander.base="debootstrap --variant=minbase bookworm"' \
    - "$image" >/dev/null
log "imported $image ($(docker image inspect -f '{{.Size}}' "$image" | awk '{printf "%.0f MB", $1/1e6}')) in $((SECONDS - start))s"
