//! Writing a run's and an experiment's files.

use std::path::{Path, PathBuf};

use serde::Serialize;

/// Writing an output failed.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: cannot encode JSON: {message}")]
    Json { path: PathBuf, message: String },
    #[error("{path}: cannot draw the figure: {message}")]
    Plot { path: PathBuf, message: String },
}

impl OutputError {
    pub fn io(path: &Path) -> impl Fn(std::io::Error) -> Self + '_ {
        move |source| Self::Io { path: path.to_path_buf(), source }
    }

    pub fn plot(path: &Path) -> impl Fn(plot::PlotError) -> Self + '_ {
        move |e| Self::Plot { path: path.to_path_buf(), message: e.to_string() }
    }
}

/// Writes any serialisable value as pretty JSON with a final newline.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), OutputError> {
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|e| OutputError::Json { path: path.to_path_buf(), message: e.to_string() })?;
    text.push('\n');
    std::fs::write(path, text).map_err(OutputError::io(path))
}

/// Creates `dir` and its parents.
pub fn create_dir(dir: &Path) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(OutputError::io(dir))
}
