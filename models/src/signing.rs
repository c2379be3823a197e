//! Signed weights bundles: on a network anyone can publish, so a team can require that every
//! bundle pushed into it is signed with the team's key.
//!
//! The coordinator holds the signing key ([`TeamKey`]); every robot is given its public half
//! ([`TeamPublicKey`]) and rejects a pushed bundle that is unsigned or whose signature does
//! not verify, exactly as it rejects a tampered one. Ed25519 (`ed25519-dalek`), over the
//! bundle's bytes as pushed. Keys are files of hex text: `NAME.key` (secret, mode 0600) and
//! `NAME.pub`.

use ed25519_dalek::{Signature, Signer, SigningKey, VerifyingKey};
use std::path::{Path, PathBuf};

/// The length of a signature.
pub const SIGNATURE_LEN: usize = 64;

/// Why a key file could not be used, or a bundle's signature was refused.
#[derive(Debug, thiserror::Error)]
pub enum SigningError {
    #[error("cannot read the key {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(transparent)]
    Write(#[from] support::WriteError),
    #[error("{path} is not a team key: {problem}")]
    NotAKey { path: PathBuf, problem: String },
    #[error("cannot draw a key: {0}")]
    Random(String),
    #[error("the bundle is not signed, and the team accepts only bundles signed with its key")]
    Unsigned,
    #[error("the bundle's signature does not match the team's key")]
    BadSignature,
}

/// The team's signing key, held by the coordinator.
pub struct TeamKey(SigningKey);

/// The public half of the team's key, given to every robot.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TeamPublicKey(VerifyingKey);

impl TeamKey {
    /// A new key from the operating system's randomness.
    pub fn generate() -> Result<TeamKey, SigningError> {
        let mut secret = [0u8; 32];
        getrandom::fill(&mut secret).map_err(|e| SigningError::Random(e.to_string()))?;
        Ok(TeamKey(SigningKey::from_bytes(&secret)))
    }

    /// A key from 32 secret bytes (tests, derived keys).
    pub fn from_secret(secret: [u8; 32]) -> TeamKey {
        TeamKey(SigningKey::from_bytes(&secret))
    }

    pub fn public(&self) -> TeamPublicKey {
        TeamPublicKey(self.0.verifying_key())
    }

    /// The signature of `bundle`'s bytes.
    pub fn sign(&self, bundle: &[u8]) -> [u8; SIGNATURE_LEN] {
        self.0.sign(bundle).to_bytes()
    }

    /// Writes the key to `path` (readable by its owner only, from the moment the file is
    /// created) and its public half to `public`.
    pub fn save(&self, path: &Path, public: &Path) -> Result<(), SigningError> {
        let secret = hex::encode(self.0.to_bytes()) + "\n";
        support::write_secret_atomically(path, secret.as_bytes())?;
        let text = hex::encode(self.public().0.as_bytes()) + "\n";
        Ok(support::write_atomically(public, text.as_bytes())?)
    }

    /// Reads a key written by [`TeamKey::save`].
    pub fn load(path: &Path) -> Result<TeamKey, SigningError> {
        Ok(TeamKey(SigningKey::from_bytes(&read_32(path)?)))
    }
}

impl TeamPublicKey {
    /// Reads a public key written by [`TeamKey::save`].
    pub fn load(path: &Path) -> Result<TeamPublicKey, SigningError> {
        VerifyingKey::from_bytes(&read_32(path)?)
            .map(TeamPublicKey)
            .map_err(|e| SigningError::NotAKey {
                path: path.to_path_buf(),
                problem: e.to_string(),
            })
    }

    /// Checks that `signature` is the team's signature of `bundle`.
    pub fn verify(
        &self,
        bundle: &[u8],
        signature: Option<&[u8; SIGNATURE_LEN]>,
    ) -> Result<(), SigningError> {
        let signature = Signature::from_bytes(signature.ok_or(SigningError::Unsigned)?);
        self.0
            .verify_strict(bundle, &signature)
            .map_err(|_| SigningError::BadSignature)
    }
}

/// The 32 bytes a key file holds as 64 hex digits.
fn read_32(path: &Path) -> Result<[u8; 32], SigningError> {
    let text = std::fs::read_to_string(path).map_err(|source| SigningError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let not_a_key = |problem: &str| SigningError::NotAKey {
        path: path.to_path_buf(),
        problem: problem.to_owned(),
    };
    let mut out = [0u8; 32];
    hex::decode_to_slice(text.trim(), &mut out).map_err(|_| not_a_key("expected 64 hex digits"))?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_signature_verifies_only_with_the_team_key_and_the_same_bytes() {
        let key = TeamKey::from_secret([7; 32]);
        let other = TeamKey::from_secret([8; 32]);
        let bundle = b"weights";
        let signature = key.sign(bundle);
        assert!(key.public().verify(bundle, Some(&signature)).is_ok());
        assert!(matches!(
            key.public().verify(b"weightz", Some(&signature)),
            Err(SigningError::BadSignature)
        ));
        assert!(matches!(
            other.public().verify(bundle, Some(&signature)),
            Err(SigningError::BadSignature)
        ));
        assert!(matches!(
            key.public().verify(bundle, None),
            Err(SigningError::Unsigned)
        ));
    }

    #[test]
    fn keys_round_trip_through_files_and_bad_files_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let (secret, public) = (dir.path().join("team.key"), dir.path().join("team.pub"));
        let key = TeamKey::generate().unwrap();
        key.save(&secret, &public).unwrap();
        assert_eq!(TeamKey::load(&secret).unwrap().public(), key.public());
        assert_eq!(TeamPublicKey::load(&public).unwrap(), key.public());
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(&secret).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, 0o600);
        std::fs::write(&public, "not hex\n").unwrap();
        let e = TeamPublicKey::load(&public).unwrap_err().to_string();
        assert!(e.contains("team.pub") && e.contains("64 hex digits"), "{e}");
    }
}
