//! Expert data sets: random instances of a scenario labelled with the greedy expert's choice.
//!
//! A data set stores instances, not features: any feature set can be computed from it later,
//! and it stays small. `DIR/manifest.json` says what it holds; `DIR/instances.bin` is the
//! instances in order, each as LEB128 varints: the robots' cells (`y * width + x`), the
//! target count, the targets' cells as ascending gaps, then one byte per robot with the
//! expert's primitive. About 300 bytes per instance at N = 20.
//!
//! Instance `i` is drawn from its own generator seeded by `(seed, i)`, so a data set is
//! reproducible from its seed and can be generated in parallel.

use indicatif::{ProgressBar, ProgressStyle};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use tracking::{Cell, Primitive, planner};
use world_sim::{Scenario, World};

/// The data set format this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;
const FORMAT_NAME: &str = "tracking-expert-dataset";
const MANIFEST: &str = "manifest.json";
const INSTANCES: &str = "instances.bin";

/// What a data set directory holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub format: String,
    pub version: u32,
    /// The scenario, in full, so the set can be read without the preset it came from.
    pub scenario: Scenario,
    pub robots: usize,
    pub instances: usize,
    pub seed: u64,
    pub width: u32,
    pub height: u32,
    /// Fractions of instances for training and validation; the rest is the test split.
    pub train_fraction: f64,
    pub validation_fraction: f64,
    /// FNV-1a 64 of `instances.bin`, to catch truncation and tampering.
    pub checksum: String,
    pub bytes: u64,
}

/// One labelled instance.
#[derive(Clone, Debug, PartialEq)]
pub struct Example {
    pub world: World,
    /// The expert's (greedy's) primitive for each robot.
    pub labels: Vec<Primitive>,
}

/// A data set that could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path} already holds a data set; choose another directory or remove it first")]
    Exists { path: String },
    #[error("{path}: not a data set manifest: {message}")]
    Manifest { path: String, message: String },
    #[error(
        "{path}: data set format version {found}, this build reads version {FORMAT_VERSION}; regenerate it with `coordinator dataset`"
    )]
    Version { path: String, found: u32 },
    #[error("{path}: {problem}")]
    Corrupt { path: String, problem: String },
    #[error("cannot draw a linked instance of `{scenario}` with {robots} robots")]
    Unlinkable { scenario: String, robots: usize },
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> DatasetError + '_ {
    move |source| DatasetError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Writes a data set's file atomically.
fn write(path: &Path, bytes: &[u8]) -> Result<(), DatasetError> {
    support::write_atomically(path, bytes).map_err(|e| io_error(path)(e.into()))
}

/// The generator of instance `index` of the data set with seed `seed`.
pub fn instance_rng(seed: u64, index: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index);
    rng
}

/// Draws instance `index` and labels it with the expert.
pub fn example(
    scenario: &Scenario,
    robots: usize,
    seed: u64,
    index: u64,
) -> Result<Example, DatasetError> {
    let world =
        World::try_generate(scenario, robots, &mut instance_rng(seed, index)).ok_or_else(|| {
            DatasetError::Unlinkable {
                scenario: scenario.name.clone(),
                robots,
            }
        })?;
    let labels = planner::greedy(&world.coverage_table());
    Ok(Example { world, labels })
}

/// Generates `instances` labelled instances into the new directory `dir`, on `threads`
/// threads, with a progress bar. Refuses a directory that already holds a data set.
pub fn generate(
    scenario: &Scenario,
    robots: usize,
    instances: usize,
    seed: u64,
    dir: &Path,
    threads: usize,
) -> Result<Manifest, DatasetError> {
    if dir.join(MANIFEST).exists() {
        return Err(DatasetError::Exists {
            path: dir.display().to_string(),
        });
    }
    std::fs::create_dir_all(dir).map_err(io_error(dir))?;
    let progress = ProgressBar::new(instances as u64).with_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({per_sec}, eta {eta})")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    progress.set_message(format!("{} instances, N = {robots}", scenario.name));
    let threads = threads.max(1);
    let chunk = instances.div_ceil(threads).max(1);
    let parts: Vec<Result<Vec<u8>, DatasetError>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..instances)
            .step_by(chunk)
            .map(|start| {
                let progress = progress.clone();
                s.spawn(move || {
                    let mut bytes = Vec::with_capacity(chunk * 320);
                    for i in start..(start + chunk).min(instances) {
                        let ex = example(scenario, robots, seed, i as u64)?;
                        encode(&ex, &mut bytes);
                        if i % 256 == 0 {
                            progress.inc(256.min(instances - i) as u64);
                        }
                    }
                    Ok(bytes)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("generator thread"))
            .collect()
    });
    progress.finish();
    let mut bytes = Vec::new();
    for part in parts {
        bytes.extend_from_slice(&part?);
    }
    let grid = scenario.grid(robots);
    let manifest = Manifest {
        format: FORMAT_NAME.to_owned(),
        version: FORMAT_VERSION,
        scenario: scenario.clone(),
        robots,
        instances,
        seed,
        width: grid.width,
        height: grid.height,
        train_fraction: 0.6,
        validation_fraction: 0.2,
        checksum: format!("{:016x}", support::content_hash(&bytes)),
        bytes: bytes.len() as u64,
    };
    // Instances first, manifest last: a directory with a manifest is always complete.
    let data_path = dir.join(INSTANCES);
    write(&data_path, &bytes)?;
    let manifest_path = dir.join(MANIFEST);
    let text = serde_json::to_string_pretty(&manifest).expect("a manifest serializes");
    write(&manifest_path, text.as_bytes())?;
    Ok(manifest)
}

/// A data set read back into memory.
#[derive(Clone, Debug)]
pub struct Dataset {
    pub manifest: Manifest,
    pub examples: Vec<Example>,
    pub dir: PathBuf,
    /// Labelled states added to the training split in memory (DAgger's), not on disk.
    pub extra_training: Vec<Example>,
}

impl Dataset {
    /// Reads and checks the data set in `dir`.
    pub fn load(dir: &Path) -> Result<Dataset, DatasetError> {
        let manifest_path = dir.join(MANIFEST);
        let text = std::fs::read_to_string(&manifest_path).map_err(io_error(&manifest_path))?;
        let shown = manifest_path.display().to_string();
        let value: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| DatasetError::Manifest {
                path: shown.clone(),
                message: e.to_string(),
            })?;
        if value.get("format").and_then(|f| f.as_str()) != Some(FORMAT_NAME) {
            return Err(DatasetError::Manifest {
                path: shown,
                message: format!("`format` is not \"{FORMAT_NAME}\""),
            });
        }
        let found = value.get("version").and_then(|v| v.as_u64()).unwrap_or(0) as u32;
        if found != FORMAT_VERSION {
            return Err(DatasetError::Version { path: shown, found });
        }
        let manifest: Manifest =
            serde_json::from_value(value).map_err(|e| DatasetError::Manifest {
                path: shown.clone(),
                message: e.to_string(),
            })?;
        let data_path = dir.join(INSTANCES);
        let bytes = std::fs::read(&data_path).map_err(io_error(&data_path))?;
        let corrupt = |problem: String| DatasetError::Corrupt {
            path: data_path.display().to_string(),
            problem,
        };
        let checksum = support::content_hash(&bytes);
        if bytes.len() as u64 != manifest.bytes || format!("{checksum:016x}") != manifest.checksum {
            return Err(corrupt(format!(
                "{} bytes with checksum {checksum:016x}, the manifest says {} bytes with checksum {}: truncated or modified",
                bytes.len(),
                manifest.bytes,
                manifest.checksum
            )));
        }
        let geometry = manifest
            .scenario
            .geometry_on(tracking::Grid::new(manifest.width, manifest.height));
        let mut reader = Reader {
            bytes: &bytes,
            at: 0,
        };
        let mut examples = Vec::with_capacity(manifest.instances);
        for i in 0..manifest.instances {
            let ex = decode(&mut reader, &manifest, geometry)
                .ok_or_else(|| corrupt(format!("instance {i} cannot be decoded")))?;
            examples.push(ex);
        }
        if reader.at != bytes.len() {
            return Err(corrupt("bytes left after the last instance".into()));
        }
        Ok(Dataset {
            manifest,
            examples,
            dir: dir.to_owned(),
            extra_training: Vec::new(),
        })
    }

    /// The training, validation and test splits, in that order.
    pub fn splits(&self) -> (&[Example], &[Example], &[Example]) {
        let n = self.examples.len();
        let train = (n as f64 * self.manifest.train_fraction).round() as usize;
        let validation = (n as f64 * self.manifest.validation_fraction).round() as usize;
        let (a, rest) = self.examples.split_at(train.min(n));
        let (b, c) = rest.split_at(validation.min(rest.len()));
        (a, b, c)
    }
}

fn encode(ex: &Example, out: &mut Vec<u8>) {
    let width = ex.world.robot.geometry.grid.width as u64;
    let cell = |c: &Cell| c.y as u64 * width + c.x as u64;
    for r in &ex.world.robots {
        put_varint(out, cell(r));
    }
    let mut targets: Vec<u64> = ex.world.targets.iter().map(cell).collect();
    targets.sort_unstable();
    put_varint(out, targets.len() as u64);
    let mut previous = 0;
    for t in targets {
        put_varint(out, t - previous);
        previous = t;
    }
    out.extend(ex.labels.iter().map(|&p| p as u8));
}

fn decode(reader: &mut Reader<'_>, m: &Manifest, geometry: tracking::Geometry) -> Option<Example> {
    let width = u64::from(m.width);
    let area = width * u64::from(m.height);
    let cell = |v: u64| (v < area).then(|| Cell::new((v % width) as i32, (v / width) as i32));
    let robots = (0..m.robots)
        .map(|_| reader.varint().and_then(cell))
        .collect::<Option<Vec<_>>>()?;
    let count = reader.varint()?;
    if count > area {
        return None;
    }
    let mut targets = Vec::with_capacity(count as usize);
    let mut at = 0u64;
    for _ in 0..count {
        at = at.checked_add(reader.varint()?)?;
        targets.push(cell(at)?);
    }
    let labels = (0..m.robots)
        .map(|_| {
            reader
                .byte()
                .and_then(|b| Primitive::from_index(b as usize))
        })
        .collect::<Option<Vec<_>>>()?;
    let world = World::from_positions(&m.scenario, geometry, robots, targets);
    Some(Example { world, labels })
}

fn put_varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn byte(&mut self) -> Option<u8> {
        let b = *self.bytes.get(self.at)?;
        self.at += 1;
        Some(b)
    }

    fn varint(&mut self) -> Option<u64> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let b = self.byte()?;
            v |= u64::from(b & 0x7f) << shift;
            if b & 0x80 == 0 {
                return Some(v);
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_and_is_reproducible() {
        let scenario = Scenario::resolve("paper").unwrap();
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a");
        let b = dir.path().join("b");
        generate(&scenario, 20, 300, 5, &a, 2).unwrap();
        generate(&scenario, 20, 300, 5, &b, 1).unwrap();
        assert_eq!(
            std::fs::read(a.join(INSTANCES)).unwrap(),
            std::fs::read(b.join(INSTANCES)).unwrap()
        );
        let set = Dataset::load(&a).unwrap();
        assert_eq!(set.examples.len(), 300);
        for (i, ex) in set.examples.iter().enumerate() {
            let fresh = example(&scenario, 20, 5, i as u64).unwrap();
            let mut targets = fresh.world.targets.clone();
            targets.sort_by_key(|c| (c.y, c.x));
            assert_eq!(ex.world.robots, fresh.world.robots);
            assert_eq!(ex.world.targets, targets);
            assert_eq!(ex.labels, fresh.labels);
        }
        let (train, val, test) = set.splits();
        assert_eq!((train.len(), val.len(), test.len()), (180, 60, 60));
    }

    #[test]
    fn refuses_to_overwrite_and_detects_tampering() {
        let scenario = Scenario::resolve("paper").unwrap();
        let dir = tempfile::tempdir().unwrap();
        generate(&scenario, 6, 20, 1, dir.path(), 1).unwrap();
        assert!(matches!(
            generate(&scenario, 6, 20, 1, dir.path(), 1),
            Err(DatasetError::Exists { .. })
        ));
        let data = dir.path().join(INSTANCES);
        let mut bytes = std::fs::read(&data).unwrap();
        bytes.truncate(bytes.len() - 3);
        std::fs::write(&data, &bytes).unwrap();
        let err = Dataset::load(dir.path()).unwrap_err().to_string();
        assert!(err.contains("truncated or modified"), "{err}");
    }

    #[test]
    fn another_version_is_refused() {
        let scenario = Scenario::resolve("paper").unwrap();
        let dir = tempfile::tempdir().unwrap();
        generate(&scenario, 6, 5, 1, dir.path(), 1).unwrap();
        let path = dir.path().join(MANIFEST);
        let text = std::fs::read_to_string(&path)
            .unwrap()
            .replace("\"version\": 1", "\"version\": 7");
        std::fs::write(&path, text).unwrap();
        let err = Dataset::load(dir.path()).unwrap_err().to_string();
        assert!(err.contains("version 7"), "{err}");
    }
}
