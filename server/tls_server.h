// Copyright 2026 The Lunar Lander Service Authors.
//
// The gRPC server credentials lander-server listens with: plaintext, or TLS from certificate
// files that gRPC's file-watcher provider re-reads every `refresh_seconds`, so certificates
// replaced on disk are served to new connections without a restart (replace the files by
// rename, key first, so a reader never sees half a file). With a client CA, clients must
// present a certificate it signed (mutual TLS).
//
// Thread-safety: free functions without shared state.

#ifndef LANDER_SERVER_TLS_SERVER_H_
#define LANDER_SERVER_TLS_SERVER_H_

#include <grpcpp/security/server_credentials.h>

#include <memory>
#include <string>

#include "server/sim/status.h"

namespace lander::server {

struct TlsFiles {
  std::string cert;       // PEM certificate chain, leaf first; empty = plaintext
  std::string key;        // PEM private key of the leaf
  std::string client_ca;  // PEM CA bundle; non-empty = client certificates required
  unsigned refresh_seconds = 10;
};

// INVALID_ARGUMENT unless cert and key are both given or both empty, every file given
// parses as PEM, and the key belongs to the certificate. The message names the file.
Status CheckTlsFiles(const TlsFiles& files);

// Insecure credentials when files.cert is empty. REQUIRES: CheckTlsFiles(files).ok().
std::shared_ptr<grpc::ServerCredentials> MakeServerCredentials(const TlsFiles& files);

}  // namespace lander::server

#endif  // LANDER_SERVER_TLS_SERVER_H_
