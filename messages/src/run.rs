//! One run's iceoryx2 world: its name, its explicit `Config`, its nodes and
//! its teardown.
//!
//! A run named `abc` uses the file prefix `lsv_abc_` (shared memory lives in
//! `/dev/shm/lsv_abc_*`) and the root directory `/tmp/lsv-abc/` (node and
//! service files, the listeners' unix sockets, whose paths must stay under
//! the 108 bytes of `sun_path`: hence short names). Run names are lowercase
//! letters and digits only, so no run's prefix is the beginning of another's
//! and the teardown's `/dev/shm` match cannot hit a neighbour. The `Config`
//! starts from `Config::default()`: no configuration file is ever read.

use std::path::{Path as StdPath, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{SystemTime, UNIX_EPOCH};

use iceoryx2::node::{NodeState, NodeView};
use iceoryx2::prelude::*;

use crate::{Ipc, RunError};

/// Where iceoryx2 puts its shared-memory files.
pub const SHM_DIR: &str = "/dev/shm";

/// How long teardown waits for another cleaner of the same dead node.
const CLEANUP_WAIT: std::time::Duration = std::time::Duration::from_secs(2);

/// A run's name: 1 to [`RunName::MAX_LEN`] lowercase ASCII letters or digits.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct RunName(String);

impl RunName {
    pub const MAX_LEN: usize = 20;

    pub fn new(name: &str) -> Result<Self, RunError> {
        let bad = |reason| RunError::BadName { name: name.to_owned(), reason };
        if name.is_empty() || name.len() > Self::MAX_LEN {
            return Err(bad("must have 1 to 20 characters"));
        }
        if !name.bytes().all(|b| b.is_ascii_lowercase() || b.is_ascii_digit()) {
            return Err(bad("may hold only lowercase ASCII letters and digits"));
        }
        Ok(Self(name.to_owned()))
    }

    /// A name no other live process uses: `tag` (at most 8 characters), then
    /// this process's id, a per-process counter and the clock's sub-second
    /// digits, in base 36.
    pub fn unique(tag: &str) -> Result<Self, RunError> {
        static COUNTER: AtomicU32 = AtomicU32::new(0);
        if tag.len() > 8 {
            return Err(RunError::BadName {
                name: tag.to_owned(),
                reason: "a unique-name tag has at most 8 characters",
            });
        }
        let nanos = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.subsec_nanos());
        let count = COUNTER.fetch_add(1, Ordering::Relaxed);
        let name = format!("{tag}{}{}{}", base36(std::process::id()), base36(count % 1296), base36(nanos % 1296));
        Self::new(&name[..name.len().min(Self::MAX_LEN)])
    }

    pub fn as_str(&self) -> &str {
        &self.0
    }
}

/// What [`Run::teardown`] removed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TeardownReport {
    /// Dead nodes whose stale resources were removed through iceoryx2.
    pub dead_nodes_cleaned: usize,
    /// Nodes iceoryx2 could not classify (inaccessible or inconsistent).
    pub unclassified_nodes: usize,
    pub root_removed: bool,
    pub shm_files_removed: usize,
}

/// One run: its name, file prefix, root directory and iceoryx2 `Config`.
#[derive(Debug, Clone)]
pub struct Run {
    name: RunName,
    prefix: String,
    root: PathBuf,
    config: Config,
}

impl Run {
    pub fn new(name: RunName) -> Result<Self, RunError> {
        let prefix = format!("lsv_{}_", name.as_str());
        let root = format!("/tmp/lsv-{}/", name.as_str());
        let bad = |what, value: &str| RunError::BadConfigValue {
            name: name.as_str().to_owned(),
            what,
            value: value.to_owned(),
        };
        let mut config = Config::default();
        config.global.prefix = FileName::new(prefix.as_bytes()).map_err(|_| bad("prefix", &prefix))?;
        config.global.set_root_path(&Path::new(root.as_bytes()).map_err(|_| bad("root path", &root))?);
        Ok(Self { name, prefix, root: PathBuf::from(root), config })
    }

    pub fn name(&self) -> &RunName {
        &self.name
    }

    /// The run's iceoryx2 configuration: pass it to every node.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The `global.prefix` of every shared-memory file of the run.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// The run's root directory (ends with `/`).
    pub fn root(&self) -> &StdPath {
        &self.root
    }

    /// A node of this run, named `name` (a label in node listings).
    pub fn node(&self, name: &str) -> Result<Node<Ipc>, RunError> {
        self.node_with(name, SignalHandlingMode::HandleTerminationRequests)
    }

    /// A node with an explicit signal handling: `Disabled` when the process
    /// handles SIGTERM/SIGINT itself.
    pub fn node_with(&self, name: &str, signals: SignalHandlingMode) -> Result<Node<Ipc>, RunError> {
        let creation = |source| RunError::NodeCreation { run: self.name.0.clone(), node: name.to_owned(), source };
        let node_name = NodeName::new(name)
            .map_err(|_| RunError::BadNodeName { run: self.name.0.clone(), node: name.to_owned() })?;
        NodeBuilder::new()
            .name(&node_name)
            .config(&self.config)
            .signal_handling_mode(signals)
            .create::<Ipc>()
            .map_err(creation)
    }

    /// Everything of the run still on disk: the root directory if it exists
    /// and the `/dev/shm` files with the run's prefix.
    pub fn leftovers(&self) -> Result<Vec<PathBuf>, RunError> {
        let mut out = Vec::new();
        if self.root.exists() {
            out.push(self.root.clone());
        }
        out.extend(self.shm_files()?);
        Ok(out)
    }

    /// Takes every group and other permission off the run's files: its
    /// root directory becomes 0700 (iceoryx2 makes it 0750; what is inside
    /// is then out of other users' reach) and its shared-memory files lose
    /// their group and other bits (iceoryx2 creates its node counter,
    /// `*.global_mgmt`, readable and writable by everyone, whatever the
    /// configuration says). Call it once the first node of the run exists;
    /// every process of the run is one user's. Returns the files changed.
    pub fn restrict_access(&self) -> Result<usize, RunError> {
        use std::os::unix::fs::PermissionsExt;
        let chmod = |path: &StdPath, keep: u32| -> Result<bool, RunError> {
            let io = |source| RunError::Restrict { run: self.name.0.clone(), path: path.to_path_buf(), source };
            let mode = std::fs::metadata(path).map_err(io)?.permissions().mode();
            if mode & 0o077 == 0 {
                return Ok(false);
            }
            std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode & keep)).map_err(io)?;
            Ok(true)
        };
        let mut changed = usize::from(self.root.exists() && chmod(&self.root, 0o700)?);
        for file in self.shm_files()? {
            changed += usize::from(chmod(&file, 0o700)?);
        }
        Ok(changed)
    }

    /// Removes the stale resources of the run's dead nodes (a stage process
    /// that died without cleaning up): their ports' places in the services
    /// become free for the process that replaces them. Returns how many
    /// nodes were cleaned; live nodes are left alone.
    pub fn remove_dead_nodes(&self) -> Result<usize, RunError> {
        let mut dead = Vec::new();
        Node::<Ipc>::list(&self.config, |state| {
            if let NodeState::Dead(view) = state {
                dead.push(view);
            }
            CallbackProgression::Continue
        })
        .map_err(|source| RunError::NodeList { run: self.name.0.clone(), root: self.root.clone(), source })?;
        Ok(dead.into_iter().filter_map(|view| view.blocking_remove_stale_resources(CLEANUP_WAIT).ok()).count())
    }

    /// Removes the run's resources: first the stale resources of dead nodes
    /// (through iceoryx2, so services they shared are updated), then the root
    /// directory, then `/dev/shm/<prefix>*`. Refuses while a node of the run
    /// is alive (its files would vanish under it); drop this process's nodes
    /// and ports first. Idempotent: a second call finds nothing to do.
    pub fn teardown(&self) -> Result<TeardownReport, RunError> {
        let mut report = TeardownReport::default();
        if self.root.exists() {
            let mut alive_pids = Vec::new();
            let mut dead = Vec::new();
            Node::<Ipc>::list(&self.config, |state| {
                match state {
                    NodeState::Alive(view) => {
                        alive_pids.push(view.details().as_ref().map_or(0, |d| d.process_id().value() as u32))
                    }
                    NodeState::Dead(view) => dead.push(view),
                    NodeState::Inaccessible(_) | NodeState::Undefined(_) => report.unclassified_nodes += 1,
                }
                CallbackProgression::Continue
            })
            .map_err(|source| RunError::NodeList {
                run: self.name.0.clone(),
                root: self.root.clone(),
                source,
            })?;
            if !alive_pids.is_empty() {
                return Err(RunError::NodesAlive {
                    run: self.name.0.clone(),
                    alive: alive_pids.len(),
                    pids: alive_pids,
                });
            }
            for view in dead {
                // A failure leaves files behind that the removals below take.
                // Blocking: another thread of this process may hold iceoryx2's
                // process-wide cleanup lock for a moment.
                if view.blocking_remove_stale_resources(CLEANUP_WAIT).is_ok() {
                    report.dead_nodes_cleaned += 1;
                }
            }
            remove(&self.name, &self.root, |p| std::fs::remove_dir_all(p))?;
            report.root_removed = true;
        }
        for file in self.shm_files()? {
            remove(&self.name, &file, |p| std::fs::remove_file(p))?;
            report.shm_files_removed += 1;
        }
        Ok(report)
    }

    fn shm_files(&self) -> Result<Vec<PathBuf>, RunError> {
        let io = |source| RunError::Remove { run: self.name.0.clone(), path: PathBuf::from(SHM_DIR), source };
        let mut out = Vec::new();
        for entry in std::fs::read_dir(SHM_DIR).map_err(io)? {
            let entry = entry.map_err(io)?;
            if entry.file_name().as_encoded_bytes().starts_with(self.prefix.as_bytes()) {
                out.push(entry.path());
            }
        }
        out.sort();
        Ok(out)
    }
}

/// Where iceoryx2 puts the runs' root directories (`/tmp/lsv-<name>/`).
const ROOT_PARENT: &str = "/tmp";

/// The runs whose files (a root directory `/tmp/lsv-<name>/` or shared
/// memory `/dev/shm/lsv_<name>_*`) were all last changed at least `min_age`
/// ago, by name: candidates for [`clean_stale_runs`].
pub fn stale_runs(min_age: std::time::Duration) -> Result<Vec<RunName>, RunError> {
    let now = SystemTime::now();
    // per run name, the newest change of any of its files
    let mut newest: std::collections::BTreeMap<String, SystemTime> = std::collections::BTreeMap::new();
    let mut scan = |dir: &str, name_of: &dyn Fn(&str) -> Option<String>| -> Result<(), RunError> {
        let io = |source| RunError::Remove { run: String::new(), path: PathBuf::from(dir), source };
        for entry in std::fs::read_dir(dir).map_err(io)?.flatten() {
            let file = entry.file_name();
            let Some(name) = file.to_str().and_then(name_of) else { continue };
            if RunName::new(&name).is_err() {
                continue;
            }
            let changed = entry.metadata().and_then(|m| m.modified()).unwrap_or(now);
            let slot = newest.entry(name).or_insert(changed);
            *slot = (*slot).max(changed);
        }
        Ok(())
    };
    scan(ROOT_PARENT, &|f| f.strip_prefix("lsv-").map(str::to_owned))?;
    scan(SHM_DIR, &|f| f.strip_prefix("lsv_").and_then(|r| r.split_once('_')).map(|(n, _)| n.to_owned()))?;
    Ok(newest
        .into_iter()
        .filter(|(_, t)| now.duration_since(*t).is_ok_and(|age| age >= min_age))
        .filter_map(|(n, _)| RunName::new(&n).ok())
        .collect())
}

/// One stale run looked at by [`clean_stale_runs`], and what became of it.
pub type Cleaned = (RunName, Result<TeardownReport, RunError>);

/// Tears down every [`stale_runs`] run that no live process uses (a run with
/// a live node is left alone: [`Run::teardown`] refuses it). Returns each
/// run looked at with what became of it.
pub fn clean_stale_runs(min_age: std::time::Duration) -> Result<Vec<Cleaned>, RunError> {
    Ok(stale_runs(min_age)?.into_iter().map(|name| (name.clone(), Run::new(name).and_then(|r| r.teardown()))).collect())
}

/// Removes `path`; one already gone is fine.
fn remove(run: &RunName, path: &StdPath, op: impl Fn(&StdPath) -> std::io::Result<()>) -> Result<(), RunError> {
    match op(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            Err(RunError::Remove { run: run.0.clone(), path: path.to_owned(), source: e })
        }
        _ => Ok(()),
    }
}

fn base36(mut v: u32) -> String {
    const DIGITS: &[u8; 36] = b"0123456789abcdefghijklmnopqrstuvwxyz";
    let mut out = Vec::new();
    loop {
        out.push(DIGITS[(v % 36) as usize]);
        v /= 36;
        if v == 0 {
            break;
        }
    }
    out.reverse();
    String::from_utf8_lossy(&out).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_names_are_short_lowercase_alphanumerics() {
        assert!(RunName::new("abc123").is_ok());
        for bad in ["", "a_b", "ABC", "a/b", "a.b", "abcdefghijklmnopqrstu"] {
            assert!(RunName::new(bad).is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn longest_listener_socket_path_fits_sun_path() {
        // A listener's socket is `<root><prefix><u128 id in decimal>.event`.
        let name = "z".repeat(RunName::MAX_LEN);
        let run = Run::new(RunName::new(&name).unwrap()).unwrap();
        let socket = format!("{}{}{}.event", run.root().display(), run.prefix(), u128::MAX);
        assert!(socket.len() < 108, "{} bytes: {socket}", socket.len());
    }

    #[test]
    fn unique_names_differ_within_a_process() {
        let a = RunName::unique("t").unwrap();
        let b = RunName::unique("t").unwrap();
        assert_ne!(a, b);
    }

    #[test]
    fn run_files_are_under_its_own_prefix_and_root() {
        let run = Run::new(RunName::new("xyz").unwrap()).unwrap();
        assert_eq!(run.prefix(), "lsv_xyz_");
        assert_eq!(run.root(), StdPath::new("/tmp/lsv-xyz/"));
        assert_eq!(run.config().global.prefix.as_bytes(), b"lsv_xyz_");
        assert_eq!(run.config().global.root_path().as_bytes(), b"/tmp/lsv-xyz/");
    }
}
