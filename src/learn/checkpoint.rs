//! Checkpoints: a learner's weights as safetensors, with a RON header beside
//! them (`NAME.safetensors` + `NAME.ron`) saying what they are.

use std::path::{Path, PathBuf};

use candle_core::Device;
use serde::{Deserialize, Serialize};

use super::learner::{LearnError, Learner};

/// Bumped when the tensor naming or header changes incompatibly. Version 2
/// added `checksum`; version 1 headers (which predate it) still load,
/// without the integrity check.
pub const FORMAT_VERSION: u32 = 2;

/// The last version without a checksum.
const UNCHECKED_VERSION: u32 = 1;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    pub format: String,
    pub version: u32,
    pub reach_version: String,
    pub algorithm: String,
    /// FNV-1a of the learner's spec (RON), to spot a changed configuration.
    pub spec_hash: String,
    /// Environment steps the learner had taken.
    pub step: u64,
    pub updates: u64,
    /// Every tensor with its shape.
    pub tensors: Vec<(String, Vec<usize>)>,
    /// [`checksum`] of the tensors (required from version 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checksum: Option<String>,
}

/// 64-bit FNV-1a over the tensors in name order: each name, its shape and
/// its values as little-endian f32 bytes. Flipped data bytes change it.
pub fn checksum(weights: &[(String, candle_core::Tensor)]) -> Result<String, LearnError> {
    let mut sorted: Vec<&(String, candle_core::Tensor)> = weights.iter().collect();
    sorted.sort_by(|a, b| a.0.cmp(&b.0));
    let mut h = Fnv::new();
    for (name, t) in sorted {
        h.bytes(name.as_bytes());
        h.bytes(&[0]);
        for d in t.dims() {
            h.bytes(&(*d as u64).to_le_bytes());
        }
        for x in values(t)? {
            h.bytes(&x.to_le_bytes());
        }
    }
    Ok(format!("fnv1a64:{:016x}", h.0))
}

/// A tensor's values as f32, in order.
fn values(t: &candle_core::Tensor) -> Result<Vec<f32>, LearnError> {
    Ok(t.to_dtype(candle_core::DType::F32)?.flatten_all()?.to_vec1::<f32>()?)
}

/// The first tensor (in name order) holding a NaN or infinite value: its
/// name, the index and the value.
fn non_finite(weights: &[(String, candle_core::Tensor)]) -> Result<Option<(String, usize, f32)>, LearnError> {
    for (name, t) in weights {
        if let Some((k, x)) = values(t)?.into_iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Ok(Some((name.clone(), k, x)));
        }
    }
    Ok(None)
}

struct Fnv(u64);

impl Fnv {
    fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }

    fn bytes(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= u64::from(*b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
}

/// 64-bit FNV-1a, stable across platforms and releases (unlike `DefaultHasher`).
pub fn fnv1a(text: &str) -> String {
    let mut h = Fnv::new();
    h.bytes(text.as_bytes());
    format!("{:016x}", h.0)
}

/// `NAME.safetensors` and `NAME.ron` for `NAME`, `NAME.safetensors` or
/// `NAME.ron` (other dots in NAME are kept: `dqn.v2` → `dqn.v2.safetensors`).
fn paths(path: &Path) -> (PathBuf, PathBuf) {
    let base = if path.extension().is_some_and(|e| e == "safetensors" || e == "ron") {
        path.with_extension("")
    } else {
        path.to_path_buf()
    };
    let with = |ext: &str| {
        let mut s = base.clone().into_os_string();
        s.push(ext);
        PathBuf::from(s)
    };
    (with(".safetensors"), with(".ron"))
}

/// Where [`save`] puts the weights for `path`.
pub fn weights_path(path: &Path) -> PathBuf {
    paths(path).0
}

/// Write `learner`'s weights to `path` (`.safetensors` and `.ron`). Both
/// files are written whole or not at all, and neither replaces an old
/// version unless both could be written ([`crate::durable`]). A `path`
/// that exists and is not a regular file (a directory, a device such as
/// `/dev/full`) is refused: the checkpoint is the two files beside it.
pub fn save(path: &Path, learner: &dyn Learner, spec_hash: &str, step: u64) -> Result<(), LearnError> {
    if let Ok(m) = std::fs::metadata(path) {
        if !m.is_file() {
            return Err(LearnError::Checkpoint(format!(
                "cannot save a checkpoint as {}: it is {}, not a file name (a checkpoint is the two files \
                 NAME.safetensors and NAME.ron)",
                path.display(),
                crate::durable::kind_of(&m)
            )));
        }
    }
    let (weights_path, header_path) = paths(path);
    let weights = learner.weights();
    if let Some((name, k, x)) = non_finite(&weights)? {
        return Err(LearnError::Checkpoint(format!(
            "cannot save a checkpoint: tensor `{name}` holds {x} at index {k}"
        )));
    }
    let checksum = checksum(&weights)?;
    let header = Header {
        format: "reach-checkpoint".into(),
        version: FORMAT_VERSION,
        reach_version: env!("CARGO_PKG_VERSION").into(),
        algorithm: learner.algorithm().into(),
        spec_hash: spec_hash.into(),
        step,
        updates: learner.updates(),
        tensors: weights.iter().map(|(n, t)| (n.clone(), t.dims().to_vec())).collect(),
        checksum: Some(checksum),
    };
    if let Some(dir) = weights_path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| LearnError::Checkpoint(format!("cannot create {}: {e}", dir.display())))?;
    }
    // the bytes candle's own `safetensors::save` writes, built in memory
    let bytes = safetensors::serialize(weights.iter().map(|(n, t)| (n.as_str(), t)), None)
        .map_err(|e| LearnError::Checkpoint(format!("cannot encode {}: {e}", weights_path.display())))?;
    let text = ron::ser::to_string_pretty(&header, ron::ser::PrettyConfig::new())
        .map_err(|e| LearnError::Checkpoint(format!("cannot encode the checkpoint header: {e}")))?
        + "\n";
    crate::durable::write_all_atomic(&[(&weights_path, &bytes), (&header_path, text.as_bytes())])
        .map_err(|e| LearnError::Checkpoint(e.to_string()))?;
    Ok(())
}

/// Load weights saved by [`save`] into `learner`. The header must name the
/// same algorithm; every tensor must have the learner's shape. Returns the
/// header (callers may warn when `spec_hash` differs).
pub fn load(path: &Path, learner: &mut dyn Learner) -> Result<Header, LearnError> {
    let (weights_path, header_path) = paths(path);
    let text = std::fs::read_to_string(&header_path)
        .map_err(|e| LearnError::Checkpoint(format!("cannot read checkpoint header {}: {e}", header_path.display())))?;
    let header: Header = ron::from_str(&text).map_err(|e| {
        LearnError::Checkpoint(format!("{}: not a reach checkpoint header: {e}", header_path.display()))
    })?;
    if header.format != "reach-checkpoint" || !(UNCHECKED_VERSION..=FORMAT_VERSION).contains(&header.version) {
        return Err(LearnError::Checkpoint(format!(
            "{}: checkpoint format `{}` version {} is not a version this reach reads ({UNCHECKED_VERSION} to {FORMAT_VERSION})",
            header_path.display(),
            header.format,
            header.version
        )));
    }
    match (&header.checksum, header.version) {
        (None, v) if v > UNCHECKED_VERSION => {
            return Err(LearnError::Checksum(format!(
                "{}: a version {v} checkpoint header must hold the tensors' `checksum`, and this one does not",
                header_path.display()
            )));
        }
        (Some(_), UNCHECKED_VERSION) => {
            return Err(LearnError::Checkpoint(format!(
                "{}: a version {UNCHECKED_VERSION} checkpoint header holds no `checksum`; this one has one \
                 (set `version: {FORMAT_VERSION}`)",
                header_path.display()
            )));
        }
        _ => {}
    }
    if header.algorithm != learner.algorithm() {
        return Err(LearnError::Checkpoint(format!(
            "{} holds a `{}` learner, but the agent's learner is `{}`",
            weights_path.display(),
            header.algorithm,
            learner.algorithm()
        )));
    }
    let map = candle_core::safetensors::load(&weights_path, &Device::Cpu)
        .map_err(|e| LearnError::Checkpoint(format!("cannot read {}: {e}", weights_path.display())))?;
    let mut weights: Vec<_> = map.into_iter().collect();
    weights.sort_by(|a, b| a.0.cmp(&b.0));
    let mut listed = header.tensors.clone();
    listed.sort();
    let stored: Vec<(String, Vec<usize>)> = weights.iter().map(|(n, t)| (n.clone(), t.dims().to_vec())).collect();
    if listed != stored {
        return Err(LearnError::Checkpoint(format!(
            "{}: the header lists other tensors or shapes than {} holds",
            header_path.display(),
            weights_path.display()
        )));
    }
    if let Some(expected) = &header.checksum {
        let found = checksum(&weights)?;
        if &found != expected {
            return Err(LearnError::Checksum(format!(
                "{}: the tensor data does not match the header's checksum ({found}, expected {expected}): \
                 the file is damaged or belongs to another header",
                weights_path.display()
            )));
        }
    }
    if let Some((name, k, x)) = non_finite(&weights)? {
        return Err(LearnError::NonFiniteWeights(format!(
            "{}: tensor `{name}` holds {x} at index {k}; a checkpoint's weights must be finite",
            weights_path.display()
        )));
    }
    learner
        .load_weights(&weights)
        .map_err(|e| LearnError::Checkpoint(format!("{}: {e}", weights_path.display())))?;
    Ok(header)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_keep_their_dots() {
        let (w, h) = paths(Path::new("models/dqn.v2"));
        assert_eq!(
            (w.to_str(), h.to_str()),
            (Some("models/dqn.v2.safetensors"), Some("models/dqn.v2.ron"))
        );
        let (w, h) = paths(Path::new("a/b.safetensors"));
        assert_eq!((w.to_str(), h.to_str()), (Some("a/b.safetensors"), Some("a/b.ron")));
        assert_eq!(paths(Path::new("a/b.ron")).0, PathBuf::from("a/b.safetensors"));
    }

    #[test]
    fn fnv1a_is_the_published_function() {
        assert_eq!(fnv1a(""), "cbf29ce484222325");
        assert_eq!(fnv1a("a"), "af63dc4c8601ec8c");
    }
}
