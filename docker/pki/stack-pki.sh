#!/usr/bin/env bash
# The credentials of a deployment (the compose stack, or the files a Kubernetes secretGenerator
# reads), made fresh with the openssl CLI; nothing here is ever committed:
#
#   stack-pki.sh [--if-missing] [--owner UID:GID] OUTDIR [SERVER_NAME...]
#
# OUTDIR receives
#   ca.pem                    the throwaway CA every client verifies the servers with (its key is
#                             thrown away: to rotate, run this again and restart)
#   server.pem, server.key    the servers' certificate, SAN DNS:localhost, IP:127.0.0.1 (the
#                             health probes dial 127.0.0.1) and each SERVER_NAME (the name clients
#                             dial, e.g. `server` in compose, `lander-server` in Kubernetes)
#   client.pem, client.key    a client certificate, for servers run with --tls-client-ca ca.pem
#   trainer.token             the bearer token of identity `lander-trainer`
#   client.token              the bearer token of identity `lander-client` (people, tests)
#   auth-tokens               the servers' --auth-tokens file: the tokens' SHA-256 digests only
# Keys and tokens are mode 0600, everything else 0644; --owner chowns the lot (the images run as
# uid 10001). --if-missing keeps a complete set that was made for the same SERVER_NAMEs and is
# valid for another day, so that restarting a stack does not invalidate the files its running
# containers hold; anything else is replaced.
#
# The certificates come from make-test-pki.sh and the tokens from make-token.sh, found beside
# this script (the lander-pki image) or in the repository's scripts/.
set -euo pipefail

log() { echo "stack-pki: $*" >&2; }
usage() { sed -n '5p' "$0" | sed 's/^# *//' >&2; exit 2; }

if_missing=0
owner=""
while (($# > 0)); do
  case "$1" in
    --if-missing) if_missing=1; shift ;;
    --owner) owner=${2:?--owner needs UID:GID}; shift 2 ;;
    -h | --help) sed -n '2,24p' "$0"; exit 0 ;;
    -*) log "unknown flag $1"; usage ;;
    *) break ;;
  esac
done
(($# >= 1)) || usage
out=$1
shift
names=("$@")

here="$(cd "$(dirname "$(readlink -f "$0")")" && pwd)"
tools=""
for d in "$here" "$here/../../scripts"; do
  if [[ -x "$d/make-test-pki.sh" && -x "$d/make-token.sh" ]]; then tools=$d; break; fi
done
[[ -n "$tools" ]] || { log "make-test-pki.sh and make-token.sh not found near $here"; exit 1; }

readonly files=(ca.pem server.pem server.key client.pem client.key trainer.token client.token auth-tokens)
readonly stamp=".stack-pki"  # the SERVER_NAMEs the set was made for
wanted_stamp="names: ${names[*]}"

complete_and_current() {
  local f
  for f in "${files[@]}" "$stamp"; do [[ -s "$out/$f" ]] || return 1; done
  [[ "$(cat "$out/$stamp")" == "$wanted_stamp" ]] || return 1
  openssl x509 -checkend 86400 -noout -in "$out/server.pem" >/dev/null 2>&1
}

mkdir -p "$out"
if ((if_missing)) && complete_and_current; then
  log "kept the existing set in $out (${wanted_stamp})"
  exit 0
fi

# Made aside and moved in file by file, so a reader never sees a half-written file.
tmp="$(mktemp -d "$out/.new.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
"$tools/make-test-pki.sh" "$tmp" "${names[@]}" >/dev/null
rm -f "$tmp/ca.key"
{
  echo "# lander-server --auth-tokens file made by stack-pki.sh on $(date -u +%FT%TZ)."
  echo "# <sha256 of the token> <client id> [options]; the tokens are trainer.token, client.token."
  "$tools/make-token.sh" lander-trainer "$tmp/trainer.token"
  "$tools/make-token.sh" lander-client "$tmp/client.token"
} >"$tmp/auth-tokens"
echo "$wanted_stamp" >"$tmp/$stamp"

chmod 0644 "$tmp"/*.pem "$tmp/auth-tokens" "$tmp/$stamp"
chmod 0600 "$tmp"/*.key "$tmp"/*.token
if [[ -n "$owner" ]]; then chown "$owner" "$tmp"/* "$tmp/$stamp"; fi
for f in "${files[@]}" "$stamp"; do mv -f "$tmp/$f" "$out/$f"; done
log "wrote ${files[*]} in $out (server SAN: localhost, 127.0.0.1${names[*]:+, ${names[*]}})"
