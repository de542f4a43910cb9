//! `stages.json`: what each stage of a pipeline folder was run from and what it wrote,
//! so that a stage whose inputs are unchanged is not run again.
//!
//! A stage's key is the SHA-256 of its name, the program's version and build (the
//! SHA-256 of the running executable, [`build_id`]: a rebuilt program may compute
//! differently under the same version), its parameters (as JSON) and the SHA-256 of
//! every input file's bytes, in order. Input files are named by
//! content only, so a survey copied elsewhere keys the same. A stage is skipped when its
//! recorded key equals the new one and every output it recorded is in the folder with
//! the bytes it wrote (their SHA-256 is recorded too): an output deleted or edited by
//! hand makes the stage run again. The record also keeps the stage's figures and the
//! time it took when it ran, so the report of a run that skips everything is the same
//! file as that of the run that made the outputs.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::WorkflowError;

/// The program version that goes into every key: a new release reruns every stage.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The running program's build: the SHA-256 of its executable's bytes, computed once
/// (about 30 ms for the release binary), or the version alone where the executable
/// cannot be read. Part of every key, so that outputs of another build are made again.
pub fn build_id() -> &'static str {
    static ID: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    ID.get_or_init(|| {
        std::env::current_exe()
            .and_then(std::fs::read)
            .map(|bytes| hex(&Sha256::digest(&bytes)))
            .unwrap_or_else(|_| format!("version {VERSION}"))
    })
}

/// The file's name in a pipeline folder.
pub const FILE: &str = "stages.json";

/// One stage as it last ran.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// The stage's name, such as `fit-1` or `correlate-1-2`.
    pub name: String,
    /// Its key (hex SHA-256), see the module docs.
    pub key: String,
    /// Seconds it took when it ran.
    pub time_s: f64,
    /// What it measured, for the report.
    pub figures: serde_json::Value,
    /// Each output's file name in the folder with the hex SHA-256 of its bytes.
    pub outputs: Vec<(String, String)>,
}

/// The records of a folder, in the order the stages ran.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Stages {
    /// The program version that wrote the file.
    pub version: String,
    /// One per stage.
    pub stages: Vec<Record>,
}

impl Stages {
    /// The records of `dir`, or none where it has no `stages.json` yet.
    pub fn read(dir: &Path) -> Result<Stages, WorkflowError> {
        let path = dir.join(FILE);
        match std::fs::read_to_string(&path) {
            Ok(text) => serde_json::from_str(&text).map_err(|e| WorkflowError::Stages {
                path,
                what: e.to_string(),
            }),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Stages::default()),
            Err(source) => Err(WorkflowError::Io { path, source }),
        }
    }

    /// The record of stage `name`.
    #[must_use]
    pub fn get(&self, name: &str) -> Option<&Record> {
        self.stages.iter().find(|r| r.name == name)
    }

    /// The file's text.
    #[must_use]
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("plain data") + "\n"
    }
}

/// The hex SHA-256 of a file's bytes.
pub fn file_sha256(path: &Path) -> Result<String, WorkflowError> {
    let bytes = std::fs::read(path).map_err(|source| WorkflowError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(hex(&Sha256::digest(&bytes)))
}

/// The key of a stage (see the module docs).
pub fn key(
    name: &str,
    params: &serde_json::Value,
    inputs: &[PathBuf],
) -> Result<String, WorkflowError> {
    let inputs = inputs
        .iter()
        .map(|p| file_sha256(p))
        .collect::<Result<Vec<_>, _>>()?;
    let text = serde_json::json!({
        "stage": name,
        "version": VERSION,
        "build": build_id(),
        "params": params,
        "inputs": inputs,
    })
    .to_string();
    Ok(hex(&Sha256::digest(text.as_bytes())))
}

/// Whether every output of `record` is in `dir` with the bytes it recorded.
pub fn outputs_intact(dir: &Path, record: &Record) -> bool {
    record
        .outputs
        .iter()
        .all(|(name, sha)| file_sha256(&dir.join(name)).is_ok_and(|s| s == *sha))
}

fn hex(bytes: &[u8]) -> String {
    use std::fmt::Write as _;
    bytes.iter().fold(String::new(), |mut s, b| {
        let _ = write!(s, "{b:02x}");
        s
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_build_id_is_the_running_executables_digest() {
        let exe = std::fs::read(std::env::current_exe().unwrap()).unwrap();
        assert_eq!(build_id(), hex(&Sha256::digest(&exe)));
        assert_eq!(build_id().len(), 64);
    }
}
