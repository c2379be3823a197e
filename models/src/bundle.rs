//! The weights bundle: a network's parameters and the manifest saying what they are, in one
//! validated byte blob that travels through files and IPC unchanged.
//!
//! Layout (all integers little-endian):
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `GNNBNDL\0` |
//! | 4 | format version ([`FORMAT_VERSION`]) |
//! | 4 | manifest length `m` |
//! | m | manifest, JSON |
//! | 8 | tensor section length `t` |
//! | t | tensors, a standard safetensors blob (`f32`, names as in [`weights`](crate::weights)) |
//! | 8 | FNV-1a 64-bit hash of every byte before it |
//!
//! The tensor section is plain safetensors so any tool can read the weights; the manifest sits
//! outside it so the hash covers exact bytes. The hash catches truncation, corruption and
//! accidental edits; it is not a signature against a deliberate forger. Loading checks, in
//! order: magic, version, lengths, hash, manifest, that the architecture reads the manifest's
//! feature set, and every tensor's name, shape and finiteness against the architecture.
//! Serializing is deterministic, so `to_bytes(from_bytes(b)) == b`.

use crate::architecture::GnnConfig;
use crate::features::{FeatureConfig, FeatureConfigError};
use crate::weights::{Weights, WeightsError};
use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The bundle layout this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;

const MAGIC: &[u8; 8] = b"GNNBNDL\0";
const HASH_LEN: usize = 8;

/// Why bytes are not a usable bundle. Every variant names what is wrong.
#[derive(Debug, Error)]
pub enum BundleError {
    #[error("not a weights bundle: the file does not start with the bundle magic bytes")]
    BadMagic,
    #[error(
        "bundle format version {found} is not supported (this build reads version {supported})"
    )]
    UnsupportedVersion { found: u32, supported: u32 },
    #[error("bundle truncated: {section} needs {needed} bytes, only {available} remain")]
    Truncated {
        section: &'static str,
        needed: u64,
        available: u64,
    },
    #[error("bundle has {0} unexpected bytes after its checksum")]
    TrailingBytes(usize),
    #[error(
        "bundle checksum mismatch (stored {stored:016x}, computed {computed:016x}): the bytes were corrupted or modified"
    )]
    Checksum { stored: u64, computed: u64 },
    #[error("bundle manifest is invalid: {0}")]
    Manifest(#[source] serde_json::Error),
    #[error("bundle manifest says format version {manifest}, its header says {header}")]
    VersionMismatch { manifest: u32, header: u32 },
    #[error("bundle features: {0}")]
    Features(#[from] FeatureConfigError),
    #[error(
        "bundle architecture reads {architecture} features but its feature set `{set}` has {features}"
    )]
    FeatureWidth {
        set: crate::FeatureSet,
        features: usize,
        architecture: usize,
    },
    #[error("bundle tensor section is not valid safetensors: {0}")]
    Tensors(#[source] safetensors::SafeTensorError),
    #[error("bundle tensor `{name}` has dtype {dtype}, expected F32")]
    Dtype { name: String, dtype: String },
    #[error("bundle weights do not match its manifest: {0}")]
    Weights(#[from] WeightsError),
    #[error("{action} bundle file {path}: {source}")]
    Io {
        action: &'static str,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// How the weights were made. Free-form parts go in `notes`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Training {
    /// The scenario preset trained on (e.g. `paper`).
    pub scenario: String,
    /// Team size of the training instances.
    pub robots: Option<u32>,
    /// Seed of the data set.
    pub data_seed: Option<u64>,
    /// Seed of the weight initialization and batch order.
    pub train_seed: Option<u64>,
    /// Anything else worth keeping: command line, epochs, batch size, ...
    #[serde(default)]
    pub notes: BTreeMap<String, serde_json::Value>,
}

impl Training {
    /// Whether the network was trained on the scenario named `scenario`. A bundle whose
    /// features fit another scenario still runs there, but outside what it was measured on.
    pub fn trained_on(&self, scenario: &str) -> bool {
        self.scenario == scenario
    }
}

/// What a bundle's tensors are: enough to rebuild the network and feed it correctly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub format_version: u32,
    /// Sizes, taps and shift operator.
    pub architecture: GnnConfig,
    /// The features the network reads, with the geometry they are normalized by.
    pub features: FeatureConfig,
    pub training: Training,
    /// Measured results (accuracy, coverage ratio, ...), free-form.
    #[serde(default)]
    pub metrics: BTreeMap<String, serde_json::Value>,
}

impl Manifest {
    /// A manifest of this format version for `architecture` reading `features`.
    pub fn new(architecture: GnnConfig, features: FeatureConfig, training: Training) -> Manifest {
        Manifest {
            format_version: FORMAT_VERSION,
            architecture,
            features,
            training,
            metrics: BTreeMap::new(),
        }
    }

    /// Checks that the parts agree with each other.
    pub fn validate(&self) -> Result<(), BundleError> {
        if self.format_version != FORMAT_VERSION {
            return Err(BundleError::UnsupportedVersion {
                found: self.format_version,
                supported: FORMAT_VERSION,
            });
        }
        self.features.validate()?;
        self.architecture.validate()?;
        if self.architecture.input != self.features.width() {
            return Err(BundleError::FeatureWidth {
                set: self.features.set,
                features: self.features.width(),
                architecture: self.architecture.input,
            });
        }
        Ok(())
    }
}

/// A validated manifest with weights that fit it.
#[derive(Clone, Debug, PartialEq)]
pub struct Bundle {
    manifest: Manifest,
    weights: Weights,
}

impl Bundle {
    /// Pairs `weights` with `manifest`, checking that they fit.
    pub fn new(manifest: Manifest, weights: Weights) -> Result<Bundle, BundleError> {
        manifest.validate()?;
        weights.validate(&manifest.architecture)?;
        Ok(Bundle { manifest, weights })
    }

    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    /// The manifest, for recording metrics after training; shapes cannot change through it
    /// because [`Bundle::to_bytes`] writes the architecture the weights were checked against.
    pub fn metrics_mut(&mut self) -> &mut BTreeMap<String, serde_json::Value> {
        &mut self.manifest.metrics
    }

    /// The training notes, for recording how the data was gathered (DAgger's rounds).
    pub fn training_notes_mut(&mut self) -> &mut BTreeMap<String, serde_json::Value> {
        &mut self.manifest.training.notes
    }

    pub fn weights(&self) -> &Weights {
        &self.weights
    }

    /// The bundle's bytes: deterministic, so equal bundles give equal bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let manifest = serde_json::to_vec(&self.manifest).expect("a manifest serializes");
        let tensors = self.tensor_bytes();
        let mut out =
            Vec::with_capacity(MAGIC.len() + 16 + manifest.len() + tensors.len() + HASH_LEN);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(manifest.len() as u32).to_le_bytes());
        out.extend_from_slice(&manifest);
        out.extend_from_slice(&(tensors.len() as u64).to_le_bytes());
        out.extend_from_slice(&tensors);
        let hash = support::content_hash(&out);
        out.extend_from_slice(&hash.to_le_bytes());
        out
    }

    fn tensor_bytes(&self) -> Vec<u8> {
        let tensors = self.weights.tensors();
        let bytes: Vec<Vec<u8>> = tensors
            .iter()
            .map(|(_, _, v)| v.iter().flat_map(|x| x.to_le_bytes()).collect())
            .collect();
        let views = tensors.iter().zip(&bytes).map(|((name, shape, _), b)| {
            let view =
                TensorView::new(Dtype::F32, shape.clone(), b).expect("shape matches its data");
            (name.clone(), view)
        });
        safetensors::serialize(views, None).expect("weights serialize to safetensors")
    }

    /// Parses and validates a bundle.
    pub fn from_bytes(bytes: &[u8]) -> Result<Bundle, BundleError> {
        let mut r = Reader { bytes, at: 0 };
        if r.take("magic", MAGIC.len() as u64)? != MAGIC {
            return Err(BundleError::BadMagic);
        }
        let version = u32::from_le_bytes(r.array("format version")?);
        if version != FORMAT_VERSION {
            return Err(BundleError::UnsupportedVersion {
                found: version,
                supported: FORMAT_VERSION,
            });
        }
        let manifest_len = u32::from_le_bytes(r.array("manifest length")?) as u64;
        let manifest = r.take("manifest", manifest_len)?;
        let tensors_len = u64::from_le_bytes(r.array("tensor section length")?);
        let tensors = r.take("tensor section", tensors_len)?;
        let hashed = r.at;
        let stored = u64::from_le_bytes(r.array("checksum")?);
        if r.at != bytes.len() {
            return Err(BundleError::TrailingBytes(bytes.len() - r.at));
        }
        let computed = support::content_hash(&bytes[..hashed]);
        if stored != computed {
            return Err(BundleError::Checksum { stored, computed });
        }

        let manifest: Manifest = serde_json::from_slice(manifest).map_err(BundleError::Manifest)?;
        if manifest.format_version != version {
            return Err(BundleError::VersionMismatch {
                manifest: manifest.format_version,
                header: version,
            });
        }
        manifest.validate()?;

        let st = SafeTensors::deserialize(tensors).map_err(BundleError::Tensors)?;
        let mut named = Vec::with_capacity(st.len());
        for (name, view) in st.tensors() {
            if view.dtype() != Dtype::F32 {
                return Err(BundleError::Dtype {
                    name,
                    dtype: format!("{:?}", view.dtype()),
                });
            }
            let values: Vec<f32> = view
                .data()
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect();
            named.push((current_name(name), view.shape().to_vec(), values));
        }
        let weights = Weights::from_tensors(
            &manifest.architecture,
            named.iter().map(|(n, s, v)| (n.clone(), s.clone(), &v[..])),
        )?;
        Ok(Bundle { manifest, weights })
    }

    /// Writes the bundle to `path` atomically ([`support::write_atomically`]), so a reader
    /// never sees half a bundle and a failed write leaves the old file in place.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), BundleError> {
        let path = path.as_ref();
        support::write_atomically(path, &self.to_bytes()).map_err(|e| BundleError::Io {
            action: "writing",
            path: path.to_path_buf(),
            source: e.into(),
        })
    }

    /// Reads and validates the bundle at `path`.
    pub fn load(path: impl AsRef<Path>) -> Result<Bundle, BundleError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| BundleError::Io {
            action: "reading",
            path: path.to_path_buf(),
            source,
        })?;
        Bundle::from_bytes(&bytes)
    }

    /// A short identifier of the exact weights (the bytes' checksum), for logs and for telling
    /// robots which weights they run.
    pub fn fingerprint(&self) -> u64 {
        support::content_hash(&self.to_bytes())
    }
}

/// A cursor that reports which section ran out of bytes.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, section: &'static str, len: u64) -> Result<&'a [u8], BundleError> {
        let available = (self.bytes.len() - self.at) as u64;
        if len > available {
            return Err(BundleError::Truncated {
                section,
                needed: len,
                available,
            });
        }
        let out = &self.bytes[self.at..self.at + len as usize];
        self.at += len as usize;
        Ok(out)
    }

    fn array<const N: usize>(&mut self, section: &'static str) -> Result<[u8; N], BundleError> {
        let slice = self.take(section, N as u64)?;
        Ok(slice.try_into().expect("took N bytes"))
    }
}

/// A tensor's name as this version calls it: bundles saved before the claims round was
/// renamed (2026-12-25) name its layers `intent.*`; they load unchanged, and save as
/// `claims.*`.
fn current_name(name: String) -> String {
    match name.strip_prefix("intent.") {
        Some(rest) => format!("claims.{rest}"),
        None => name,
    }
}
