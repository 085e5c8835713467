#!/usr/bin/env bash
# Makes a throwaway PKI for tests and the compose stack with the openssl CLI:
#   make-test-pki.sh OUTDIR [EXTRA_NAME...]
# writes OUTDIR/ca.pem + ca.key (a self-signed CA), server.pem + server.key (signed by the CA,
# SAN DNS:localhost, IP:127.0.0.1 and each EXTRA_NAME — an IPv4 address becomes an IP SAN,
# anything else a DNS SAN) and client.pem + client.key (signed by the CA, for mutual TLS).
# Keys are P-256, certificates valid for 30 days. Existing files in OUTDIR are overwritten.
# Nothing here is a secret worth keeping: make a fresh set per test or per stack start.
set -euo pipefail

if (($# < 1)); then
  echo "usage: $0 OUTDIR [EXTRA_SAN_NAME...]" >&2
  exit 2
fi
out=$1
shift
mkdir -p "$out"
cd "$out"

san="DNS:localhost,IP:127.0.0.1"
for name in "$@"; do
  if [[ $name =~ ^[0-9]+\.[0-9]+\.[0-9]+\.[0-9]+$ ]]; then san+=",IP:$name"; else san+=",DNS:$name"; fi
done

newkey() { openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$1" 2>/dev/null; }

newkey ca.key
openssl req -x509 -new -key ca.key -sha256 -days 30 -subj "/CN=lander test CA $RANDOM" \
  -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign" \
  -out ca.pem 2>/dev/null

# sign NAME SUBJECT EXTENSIONS: NAME.key + NAME.pem signed by ca.key
sign() {
  newkey "$1.key"
  openssl req -new -key "$1.key" -subj "$2" -out "$1.csr" 2>/dev/null
  openssl x509 -req -in "$1.csr" -CA ca.pem -CAkey ca.key -CAcreateserial -sha256 -days 30 \
    -extfile <(printf '%s\n' "$3") -out "$1.pem" 2>/dev/null
  rm -f "$1.csr"
}
sign server "/CN=lander-server" "subjectAltName=$san
extendedKeyUsage=serverAuth
basicConstraints=CA:FALSE"
sign client "/CN=lander-client" "extendedKeyUsage=clientAuth
basicConstraints=CA:FALSE"
rm -f ca.srl
chmod 600 ./*.key
echo "make-test-pki: wrote ca.pem, server.pem/.key ($san), client.pem/.key in $out"
