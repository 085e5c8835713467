#!/usr/bin/env bash
# Issues a lander-server bearer token:
#   make-token.sh CLIENT_ID TOKEN_FILE [max_envs=N] [scope=read-only]
# writes a fresh random token (32 bytes, hex) to TOKEN_FILE (mode 600; give it to the client:
# --token-file TOKEN_FILE or LANDER_TOKEN) and prints the line for the server's --auth-tokens
# file on stdout: "<sha256-hex-of-token> CLIENT_ID [options]". The server never sees the token
# itself, only its digest.
set -euo pipefail

if (($# < 2)); then
  echo "usage: $0 CLIENT_ID TOKEN_FILE [max_envs=N] [scope=read-only]" >&2
  exit 2
fi
client=$1
token_file=$2
shift 2
umask 077
token=$(openssl rand -hex 32)
printf '%s\n' "$token" >"$token_file"
digest=$(printf '%s' "$token" | sha256sum | cut -d' ' -f1)
echo "$digest $client${*:+ $*}"
