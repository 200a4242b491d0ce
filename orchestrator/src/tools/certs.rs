//! Throwaway X.509 certificates for zenoh's TLS transport with mutual
//! authentication: a certificate authority and, for each party, a
//! certificate it signs (ECDSA P-256, valid for server and client
//! authentication, naming the given hosts). Used by `railbridge bench link
//! --tls` and by the TLS tests; a real deployment makes its certificates with
//! its own tools (the README shows `openssl`).

use anyhow::Context;
use railbridge_schemas::link::TlsFiles;
use rcgen::{
    BasicConstraints, CertificateParams, DnType, ExtendedKeyUsagePurpose, IsCa, Issuer, KeyPair,
    KeyUsagePurpose,
};
use std::path::{Path, PathBuf};

/// A CA written to a directory, that signs party certificates.
pub struct TestCa {
    dir: PathBuf,
    ca_file: PathBuf,
    issuer: Issuer<'static, KeyPair>,
}

impl TestCa {
    /// Makes a CA named `name` and writes its certificate to `DIR/<name>-ca.pem`.
    pub fn new(dir: &Path, name: &str) -> anyhow::Result<Self> {
        let mut params = CertificateParams::new(Vec::<String>::new())?;
        params.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
        params
            .distinguished_name
            .push(DnType::CommonName, format!("{name} CA"));
        params.key_usages = vec![
            KeyUsagePurpose::DigitalSignature,
            KeyUsagePurpose::KeyCertSign,
            KeyUsagePurpose::CrlSign,
        ];
        let key = KeyPair::generate()?;
        let cert = params.self_signed(&key)?;
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let ca_file = dir.join(format!("{name}-ca.pem"));
        std::fs::write(&ca_file, cert.pem())
            .with_context(|| format!("cannot write {}", ca_file.display()))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            ca_file,
            issuer: Issuer::new(params, key),
        })
    }

    /// The CA certificate's file.
    pub fn ca_file(&self) -> &Path {
        &self.ca_file
    }

    /// Signs a certificate for party `party` that names `hosts` (DNS names
    /// or IP addresses, e.g. `localhost`, `127.0.0.1`), and writes it and its
    /// key to `DIR/<party>.pem` and `DIR/<party>-key.pem`.
    pub fn issue(&self, party: &str, hosts: &[&str]) -> anyhow::Result<TlsFiles> {
        let names: Vec<String> = hosts.iter().map(|h| h.to_string()).collect();
        let mut params = CertificateParams::new(names)?;
        params.distinguished_name.push(DnType::CommonName, party);
        params.use_authority_key_identifier_extension = true;
        params.key_usages = vec![KeyUsagePurpose::DigitalSignature];
        params.extended_key_usages = vec![
            ExtendedKeyUsagePurpose::ServerAuth,
            ExtendedKeyUsagePurpose::ClientAuth,
        ];
        let key = KeyPair::generate()?;
        let cert = params.signed_by(&key, &self.issuer)?;
        let cert_file = self.dir.join(format!("{party}.pem"));
        let key_file = self.dir.join(format!("{party}-key.pem"));
        std::fs::write(&cert_file, cert.pem())
            .with_context(|| format!("cannot write {}", cert_file.display()))?;
        std::fs::write(&key_file, key.serialize_pem())
            .with_context(|| format!("cannot write {}", key_file.display()))?;
        Ok(TlsFiles {
            ca_file: self.ca_file.clone(),
            cert_file,
            key_file,
        })
    }
}
