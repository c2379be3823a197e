//! The weights bundle: exact byte round trips, atomic files, and clear rejection of damaged,
//! foreign or non-finite bundles.

use burn::prelude::*;
use gnn::Gnn;
use models::bundle::Training;
use models::{
    Bundle, BundleError, FeatureConfig, FeatureSet, GnnConfig, GsoRule, Manifest, Weights,
    WeightsError,
};

fn sample() -> Bundle {
    // Until `to_bundle` has read (and so drawn) every parameter.
    let _seeded = crate::seeded::lock();
    let device = Device::flex();
    device.seed(5);
    let config = GnnConfig::for_features(FeatureSet::Paper);
    let gnn = Gnn::new(&config, &device).unwrap();
    let training = Training {
        scenario: "paper".into(),
        robots: Some(20),
        data_seed: Some(1),
        train_seed: Some(2),
        notes: [("epochs".to_string(), serde_json::json!(3))].into(),
    };
    let mut bundle = gnn
        .to_bundle(Manifest::new(
            config,
            FeatureConfig::paper(FeatureSet::Paper),
            training,
        ))
        .unwrap();
    bundle
        .metrics_mut()
        .insert("val_ratio".into(), serde_json::json!(0.93));
    bundle
}

/// Assembles bundle bytes from parts, with a correct checksum: the layout, written out.
fn assemble(manifest: &[u8], tensors: &[u8]) -> Vec<u8> {
    let mut out = b"GNNBNDL\0".to_vec();
    out.extend_from_slice(&1u32.to_le_bytes());
    out.extend_from_slice(&(manifest.len() as u32).to_le_bytes());
    out.extend_from_slice(manifest);
    out.extend_from_slice(&(tensors.len() as u64).to_le_bytes());
    out.extend_from_slice(tensors);
    let hash = support::content_hash(&out);
    out.extend_from_slice(&hash.to_le_bytes());
    out
}

/// Splits valid bundle bytes into (manifest, tensors).
fn parts(bytes: &[u8]) -> (Vec<u8>, Vec<u8>) {
    let m = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let manifest = bytes[16..16 + m].to_vec();
    let t = u64::from_le_bytes(bytes[16 + m..24 + m].try_into().unwrap()) as usize;
    (manifest, bytes[24 + m..24 + m + t].to_vec())
}

#[test]
fn bytes_round_trip_exactly() {
    let bundle = sample();
    let bytes = bundle.to_bytes();
    let back = Bundle::from_bytes(&bytes).unwrap();
    assert_eq!(back, bundle);
    assert_eq!(back.to_bytes(), bytes);
    assert_eq!(back.fingerprint(), bundle.fingerprint());
    assert_eq!(back.weights().parameter_count(), 12_125);
    // The tensor section is standard safetensors.
    let (_, tensors) = parts(&bytes);
    let st = safetensors::SafeTensors::deserialize(&tensors).unwrap();
    assert_eq!(
        st.tensor("filter.1.tap.1.weight").unwrap().shape(),
        &[32, 128]
    );
}

#[test]
fn weights_survive_burn_and_back() {
    let bundle = sample();
    let gnn = Gnn::from_bundle(&bundle, &Device::flex());
    assert_eq!(&gnn.to_weights(), bundle.weights());
}

#[test]
fn save_and_load_through_a_file() {
    let dir = std::env::temp_dir().join(format!("models-bundle-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("default.gnn");
    let bundle = sample();
    bundle.save(&path).unwrap();
    bundle.save(&path).unwrap();
    assert_eq!(Bundle::load(&path).unwrap(), bundle);
    let leftovers: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert_eq!(leftovers.len(), 1, "no temporary file is left behind");

    let missing = dir.join("missing.gnn");
    let err = Bundle::load(&missing).unwrap_err();
    assert!(matches!(err, BundleError::Io { .. }));
    assert!(err.to_string().contains("missing.gnn"), "{err}");
    // A failed save (no such directory) leaves nothing and reports the path.
    let err = bundle.save(dir.join("no/such/dir/x.gnn")).unwrap_err();
    assert!(err.to_string().contains("x.gnn"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn every_truncation_is_rejected() {
    let bytes = sample().to_bytes();
    let lengths = (0..64)
        .chain((64..bytes.len()).step_by(331))
        .chain([bytes.len() - 1]);
    for len in lengths {
        let err = Bundle::from_bytes(&bytes[..len]).unwrap_err();
        assert!(
            matches!(err, BundleError::Truncated { .. } | BundleError::BadMagic),
            "length {len}: {err}"
        );
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(matches!(
        Bundle::from_bytes(&longer),
        Err(BundleError::TrailingBytes(1))
    ));
}

#[test]
fn tampering_is_detected() {
    let bytes = sample().to_bytes();
    for at in (16..bytes.len()).step_by(97) {
        let mut bad = bytes.clone();
        bad[at] ^= 0x10;
        let err = Bundle::from_bytes(&bad).unwrap_err();
        assert!(
            matches!(
                err,
                BundleError::Checksum { .. } | BundleError::Truncated { .. }
            ),
            "byte {at}: {err}"
        );
    }
    let mut bad = bytes.clone();
    bad[0] = b'X';
    assert!(matches!(
        Bundle::from_bytes(&bad),
        Err(BundleError::BadMagic)
    ));
    let mut bad = bytes.clone();
    bad[8] = 9;
    let err = Bundle::from_bytes(&bad).unwrap_err();
    assert!(
        matches!(
            err,
            BundleError::UnsupportedVersion {
                found: 9,
                supported: 1
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("version 9"));
}

#[test]
fn non_finite_weights_are_rejected_even_with_a_valid_checksum() {
    let bundle = sample();
    let mut weights = bundle.weights().clone();
    weights.filters[1].taps[1][17] = f32::NAN;
    assert!(matches!(
        Bundle::new(bundle.manifest().clone(), weights),
        Err(BundleError::Weights(WeightsError::NonFinite {
            index: 17,
            ..
        }))
    ));

    // Rewrite the last value of the tensor section to +inf and fix up the checksum.
    // safetensors stores tensors by name, so the last one is `mlp.2.weight` ([16, 8]).
    let (manifest, mut tensors) = parts(&bundle.to_bytes());
    let last = tensors.len() - 4;
    tensors[last..].copy_from_slice(&f32::INFINITY.to_le_bytes());
    let err = Bundle::from_bytes(&assemble(&manifest, &tensors)).unwrap_err();
    assert!(
        matches!(&err, BundleError::Weights(WeightsError::NonFinite { name, index: 127, .. }) if name == "mlp.2.weight"),
        "{err}"
    );
}

#[test]
fn a_bundle_for_another_architecture_is_rejected() {
    let bundle = sample();
    let (_, tensors) = parts(&bundle.to_bytes());
    let mut manifest = bundle.manifest().clone();
    manifest.architecture.filters = vec![32, 64];
    let json = serde_json::to_vec(&manifest).unwrap();
    let err = Bundle::from_bytes(&assemble(&json, &tensors)).unwrap_err();
    assert!(
        matches!(&err, BundleError::Weights(WeightsError::Shape { name, expected, found })
            if name == "filter.1.tap.0.weight" && expected == &[32, 64] && found == &[32, 128]),
        "{err}"
    );

    // Features the architecture does not read.
    let mut manifest = bundle.manifest().clone();
    manifest.features.set = FeatureSet::Rich;
    let json = serde_json::to_vec(&manifest).unwrap();
    let err = Bundle::from_bytes(&assemble(&json, &tensors)).unwrap_err();
    assert!(
        matches!(
            err,
            BundleError::FeatureWidth {
                features: 116,
                architecture: 60,
                ..
            }
        ),
        "{err}"
    );

    // A manifest with fields this version does not know.
    let mut value: serde_json::Value = serde_json::to_value(bundle.manifest()).unwrap();
    value["architecture"]["dropout"] = serde_json::json!(0.1);
    let json = serde_json::to_vec(&value).unwrap();
    let err = Bundle::from_bytes(&assemble(&json, &tensors)).unwrap_err();
    assert!(err.to_string().contains("dropout"), "{err}");
}

#[test]
fn manifest_names_rules_and_sets_in_plain_words() {
    let mut manifest = sample().manifest().clone();
    manifest.architecture.gso = GsoRule::Mean;
    let json = serde_json::to_string(&manifest).unwrap();
    assert!(json.contains(r#""gso":"mean""#), "{json}");
    assert!(json.contains(r#""set":"paper""#), "{json}");
    assert!(json.contains(r#""taps":2"#), "{json}");
    let _: Weights = sample().weights().clone();
}

/// `bytes` with every `from` replaced by `to`, which must be as long (so that offsets hold).
fn renamed(bytes: &[u8], from: &[u8], to: &[u8]) -> Vec<u8> {
    assert_eq!(from.len(), to.len());
    let mut out = bytes.to_vec();
    let mut at = 0;
    while let Some(i) = out[at..].windows(from.len()).position(|w| w == from) {
        out[at + i..at + i + to.len()].copy_from_slice(to);
        at += i + to.len();
    }
    out
}

#[test]
fn a_bundle_saved_before_the_claims_rename_loads_as_today() {
    let (manifest, tensors) = parts(models::DEFAULT_BUNDLE);
    // The shipped default as it was saved before 2026-12-25: `intent` in the manifest, and
    // in the names of the safetensors header (the first 8 bytes give its length).
    let manifest = renamed(&manifest, b"\"claims\":", b"\"intent\":");
    let header = 8 + u64::from_le_bytes(tensors[..8].try_into().unwrap()) as usize;
    let mut old_tensors = renamed(&tensors[..header], b"\"claims.", b"\"intent.");
    old_tensors.extend_from_slice(&tensors[header..]);
    assert_ne!(old_tensors, tensors);
    let old = Bundle::from_bytes(&assemble(&manifest, &old_tensors)).unwrap();
    assert_eq!(old.manifest().architecture.claims, Some(32));
    assert_eq!(old.weights(), models::default_bundle().weights());
}
