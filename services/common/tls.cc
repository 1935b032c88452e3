#include "services/common/tls.h"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/x509.h>

#include <fstream>
#include <sstream>
#include <string>

#include "absl/strings/str_cat.h"

namespace toonstyle::service {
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
using Bio = std::unique_ptr<BIO, BioFree>;
using Cert = std::unique_ptr<X509, X509Free>;
using Key = std::unique_ptr<EVP_PKEY, KeyFree>;

absl::Status FileError(absl::string_view flag, const std::string& path,
                       absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat("flag --", flag, ": '", path, "' ", what));
}

absl::StatusOr<std::string> ReadPem(absl::string_view flag, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return FileError(flag, path, "cannot be read (missing or no permission)");
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return FileError(flag, path, "cannot be read");
  if (ss.str().empty()) return FileError(flag, path, "is empty");
  return ss.str();
}

Bio MemBio(const std::string& pem) {
  return Bio(BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())));
}

// The first certificate of a PEM file (a chain starts with the leaf).
absl::StatusOr<Cert> FirstCert(absl::string_view flag, const std::string& path,
                               const std::string& pem) {
  Bio bio = MemBio(pem);
  Cert cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  ERR_clear_error();
  if (!cert) return FileError(flag, path, "holds no PEM certificate");
  return cert;
}

}  // namespace

absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> LoadServerCredentials(
    const ServerOptions& options) {
  if (options.tls_cert.empty()) return grpc::InsecureServerCredentials();
  auto cert_pem = ReadPem("tls_cert", options.tls_cert);
  if (!cert_pem.ok()) return cert_pem.status();
  auto key_pem = ReadPem("tls_key", options.tls_key);
  if (!key_pem.ok()) return key_pem.status();
  auto cert = FirstCert("tls_cert", options.tls_cert, *cert_pem);
  if (!cert.ok()) return cert.status();
  Bio key_bio = MemBio(*key_pem);
  Key key(PEM_read_bio_PrivateKey(key_bio.get(), nullptr, nullptr, nullptr));
  ERR_clear_error();
  if (!key) {
    return FileError("tls_key", options.tls_key,
                     "holds no PEM private key (or it is encrypted)");
  }
  if (X509_check_private_key(cert->get(), key.get()) != 1) {
    ERR_clear_error();
    return FileError("tls_key", options.tls_key,
                     absl::StrCat("is not the private key of the certificate in '",
                                  options.tls_cert, "'"));
  }
  grpc::SslServerCredentialsOptions ssl;
  ssl.pem_key_cert_pairs.push_back({*key_pem, *cert_pem});
  if (!options.tls_client_ca.empty()) {
    auto ca_pem = ReadPem("tls_client_ca", options.tls_client_ca);
    if (!ca_pem.ok()) return ca_pem.status();
    if (auto ca = FirstCert("tls_client_ca", options.tls_client_ca, *ca_pem); !ca.ok()) {
      return ca.status();
    }
    ssl.pem_root_certs = *ca_pem;
    ssl.client_certificate_request =
        GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
  }
  return grpc::SslServerCredentials(ssl);
}

}  // namespace toonstyle::service
