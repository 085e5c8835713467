// Copyright 2026 The Lunar Lander Service Authors.

#include "server/tls_server.h"

#include <grpcpp/security/tls_certificate_provider.h>
#include <grpcpp/security/tls_credentials_options.h>
#include <openssl/bio.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/x509.h>

namespace lander::server {
namespace {

struct BioFree {
  void operator()(BIO* b) const { BIO_free(b); }
};
struct X509Free {
  void operator()(X509* x) const { X509_free(x); }
};
struct KeyFree {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};
using BioPtr = std::unique_ptr<BIO, BioFree>;
using X509Ptr = std::unique_ptr<X509, X509Free>;
using KeyPtr = std::unique_ptr<EVP_PKEY, KeyFree>;

Status OpenFile(const std::string& flag, const std::string& path, BioPtr* out) {
  out->reset(BIO_new_file(path.c_str(), "r"));
  if (*out == nullptr) return Status::InvalidArgument(flag + ": cannot read " + path);
  return Status::Ok();
}

Status ReadCert(const std::string& flag, const std::string& path, X509Ptr* out) {
  BioPtr bio;
  LANDER_RETURN_IF_ERROR(OpenFile(flag, path, &bio));
  out->reset(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (*out == nullptr) {
    return Status::InvalidArgument(flag + ": " + path + " holds no PEM certificate");
  }
  return Status::Ok();
}

}  // namespace

Status CheckTlsFiles(const TlsFiles& files) {
  if (files.cert.empty() != files.key.empty()) {
    return Status::InvalidArgument("--tls-cert and --tls-key go together: give both or neither");
  }
  if (files.cert.empty()) {
    if (!files.client_ca.empty()) {
      return Status::InvalidArgument("--tls-client-ca needs --tls-cert and --tls-key");
    }
    return Status::Ok();
  }
  X509Ptr cert;
  LANDER_RETURN_IF_ERROR(ReadCert("--tls-cert", files.cert, &cert));
  BioPtr bio;
  LANDER_RETURN_IF_ERROR(OpenFile("--tls-key", files.key, &bio));
  KeyPtr key(PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr));
  if (key == nullptr) {
    return Status::InvalidArgument("--tls-key: " + files.key +
                                   " holds no PEM private key (or it is encrypted)");
  }
  if (X509_check_private_key(cert.get(), key.get()) != 1) {
    return Status::InvalidArgument("--tls-key " + files.key + " is not the key of --tls-cert " +
                                   files.cert);
  }
  if (!files.client_ca.empty()) {
    X509Ptr ca;
    LANDER_RETURN_IF_ERROR(ReadCert("--tls-client-ca", files.client_ca, &ca));
  }
  return Status::Ok();
}

std::shared_ptr<grpc::ServerCredentials> MakeServerCredentials(const TlsFiles& files) {
  if (files.cert.empty()) return grpc::InsecureServerCredentials();
  using grpc::experimental::FileWatcherCertificateProvider;
  auto provider = files.client_ca.empty()
                      ? std::make_shared<FileWatcherCertificateProvider>(files.key, files.cert,
                                                                         files.refresh_seconds)
                      : std::make_shared<FileWatcherCertificateProvider>(
                            files.key, files.cert, files.client_ca, files.refresh_seconds);
  grpc::experimental::TlsServerCredentialsOptions options(provider);
  options.watch_identity_key_cert_pairs();
  if (!files.client_ca.empty()) {
    options.watch_root_certs();
    options.set_cert_request_type(GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
  } else {
    options.set_cert_request_type(GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE);
  }
  return grpc::experimental::TlsServerCredentials(options);
}

}  // namespace lander::server
