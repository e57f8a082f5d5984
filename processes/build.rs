//! Embeds `LEGSERVO_SOURCE_ID`: a hash of the sources the stage binaries
//! are built from (each workspace crate's `src/`, `build.rs` and manifest but
//! the root package's, the shaders, the root manifest and `Cargo.lock`; not
//! tests or examples). Each stage sends it in its heartbeat and the
//! supervisor, which links this crate too, refuses a stage built from other
//! sources (a stale binary left by a partial build).

use std::path::{Path, PathBuf};

fn main() {
    let crate_dir = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let root = crate_dir.parent().unwrap_or(&crate_dir).to_path_buf();
    let mut inputs: Vec<PathBuf> = vec![root.join("Cargo.toml"), root.join("Cargo.lock")];
    let mut dirs: Vec<PathBuf> =
        std::fs::read_dir(&root).map(|entries| entries.flatten().map(|e| e.path()).collect()).unwrap_or_default();
    dirs.sort();
    let mut watched: Vec<PathBuf> = inputs.clone();
    for dir in dirs.into_iter().filter(|d| d.is_dir()) {
        if dir.join("Cargo.toml").is_file() && dir != root {
            for part in ["src", "build.rs", "Cargo.toml"].map(|p| dir.join(p)) {
                // only what exists: a watched path that is missing makes
                // cargo rerun this script, and rebuild everything that
                // links this crate, on every build
                if part.is_dir() {
                    collect(&part, &mut inputs);
                    watched.push(part);
                } else if part.is_file() {
                    inputs.push(part.clone());
                    watched.push(part);
                }
            }
        } else if dir.file_name().is_some_and(|n| n == "shaders") {
            collect(&dir, &mut inputs);
            watched.push(dir);
        }
    }
    for path in &watched {
        println!("cargo:rerun-if-changed={}", path.display());
    }
    inputs[2..].sort();
    // FNV-1a over each file's path (relative to the root) and contents
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            hash = (hash ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for file in &inputs {
        eat(file.strip_prefix(&root).unwrap_or(file).to_string_lossy().as_bytes());
        eat(&[0]);
        eat(&std::fs::read(file).unwrap_or_default());
        eat(&[0]);
    }
    println!("cargo:rustc-env=LEGSERVO_SOURCE_ID={hash:016x}");
}

/// The `.rs`, `.wgsl` and `.toml` files under `dir`.
fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for path in entries.flatten().map(|e| e.path()) {
        if path.is_dir() {
            collect(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs" || e == "wgsl" || e == "toml") {
            out.push(path);
        }
    }
}
