//! HTTPS for a server other machines reach: the certificate chain and private key (PEM),
//! read once at start, with errors that name the file. rustls with the aws-lc-rs provider.

use axum_server::tls_rustls::RustlsConfig;
use rustls::pki_types::pem::PemObject;
use rustls::pki_types::{CertificateDer, PrivateKeyDer};
use std::path::Path;
use std::sync::Arc;

/// Reads `cert` (the server's certificate first, then any intermediates) and `key` (PKCS#8,
/// PKCS#1 or SEC1, unencrypted) into a TLS configuration that offers HTTP/2 and HTTP/1.1.
pub fn load(cert: &Path, key: &Path) -> Result<RustlsConfig, String> {
    let read = |path: &Path| {
        std::fs::read(path).map_err(|err| format!("TLS file {}: {err}", path.display()))
    };
    let chain = CertificateDer::pem_slice_iter(&read(cert)?)
        .collect::<Result<Vec<_>, _>>()
        .map_err(|err| format!("TLS certificate {}: {err}", cert.display()))?;
    if chain.is_empty() {
        return Err(format!(
            "TLS certificate {}: no PEM certificate (-----BEGIN CERTIFICATE-----) in the file",
            cert.display()
        ));
    }
    let private_key = PrivateKeyDer::from_pem_slice(&read(key)?).map_err(|err| {
        format!(
            "TLS key {}: no unencrypted PEM private key in the file ({err})",
            key.display()
        )
    })?;
    let provider = Arc::new(rustls::crypto::aws_lc_rs::default_provider());
    let mut config = rustls::ServerConfig::builder_with_provider(provider)
        .with_safe_default_protocol_versions()
        .map_err(|err| format!("TLS: {err}"))?
        .with_no_client_auth()
        .with_single_cert(chain, private_key)
        .map_err(|err| {
            format!(
                "TLS: {} and {} are not a certificate and its key: {err}",
                cert.display(),
                key.display()
            )
        })?;
    config.alpn_protocols = vec![b"h2".to_vec(), b"http/1.1".to_vec()];
    Ok(RustlsConfig::from_config(Arc::new(config)))
}
