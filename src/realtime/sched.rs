//! How the stage processes are scheduled, and what they got: SCHED_FIFO
//! for the loop stages where this user may have it (root, CAP_SYS_NICE, or
//! an rtprio limit from `limits.conf`), else SCHED_OTHER with the camera
//! under SCHED_IDLE (any user may lower its own process to it), so that a
//! loop stage that wakes preempts the renderer at once instead of waiting
//! for the end of its time slice.
//!
//! What each stage got is read back from `/proc/<pid>/stat` (policy,
//! real-time priority, nice) and goes into `summary.json`, with how to get
//! SCHED_FIFO where the run did not have it.

use serde::Serialize;

/// SCHED_FIFO priority of the plant, the estimator and the controller by
/// default: above every normal task, below the kernel's own real-time
/// threads (99).
pub const DEFAULT_FIFO_PRIORITY: u8 = 50;

/// How to get SCHED_FIFO for the loop stages, for a user who has not.
pub const REALTIME_HINT: &str = "SCHED_FIFO is not allowed for this user, so the plant, estimator and \
controller run under SCHED_OTHER (the camera under SCHED_IDLE): expect control-period jitter of a few \
hundred µs and some missed deadlines. To get SCHED_FIFO, give your group a real-time priority limit \
(a line `@realtime - rtprio 50` in /etc/security/limits.conf, your user in group `realtime`, then log in \
again; `ulimit -r` shows it) or run the supervisor as root.";

/// Whether `chrt -f PRIORITY true` may run here.
fn chrt_fifo(priority: u8) -> bool {
    std::process::Command::new("chrt")
        .args(["-f", &priority.to_string(), "true"])
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// This process's soft RLIMIT_RTPRIO (`Max realtime priority` in
/// `/proc/self/limits`), the highest SCHED_FIFO priority it may ask for
/// without CAP_SYS_NICE.
pub fn rtprio_limit() -> Option<u64> {
    let limits = std::fs::read_to_string("/proc/self/limits").ok()?;
    rtprio_in_limits(&limits)
}

fn rtprio_in_limits(limits: &str) -> Option<u64> {
    let line = limits.lines().find(|l| l.starts_with("Max realtime priority"))?;
    let soft = line["Max realtime priority".len()..].split_whitespace().next()?;
    if soft == "unlimited" {
        return Some(u64::from(u8::MAX));
    }
    soft.parse().ok()
}

/// The SCHED_FIFO priority the loop stages get: [`DEFAULT_FIFO_PRIORITY`]
/// where this process may start children under it (root, CAP_SYS_NICE or
/// a limit that high), else the rtprio limit where it is at least 1, else
/// none. Tried once with `chrt -f P true`.
pub fn fifo_priority() -> Option<u8> {
    static PRIORITY: std::sync::OnceLock<Option<u8>> = std::sync::OnceLock::new();
    *PRIORITY.get_or_init(|| {
        if chrt_fifo(DEFAULT_FIFO_PRIORITY) {
            return Some(DEFAULT_FIFO_PRIORITY);
        }
        let limit = rtprio_limit().unwrap_or(0).min(u64::from(DEFAULT_FIFO_PRIORITY)) as u8;
        (limit >= 1 && chrt_fifo(limit)).then_some(limit)
    })
}

/// A process's scheduling as the kernel reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Policy {
    Other { nice: i32 },
    Fifo { priority: u32 },
    RoundRobin { priority: u32 },
    Batch { nice: i32 },
    Idle,
    Deadline,
}

impl Policy {
    /// Whether it is one of the real-time policies.
    pub fn realtime(self) -> bool {
        matches!(self, Self::Fifo { .. } | Self::RoundRobin { .. } | Self::Deadline)
    }
}

impl std::fmt::Display for Policy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Other { nice: 0 } => f.write_str("SCHED_OTHER"),
            Self::Other { nice } => write!(f, "SCHED_OTHER nice {nice}"),
            Self::Fifo { priority } => write!(f, "SCHED_FIFO {priority}"),
            Self::RoundRobin { priority } => write!(f, "SCHED_RR {priority}"),
            Self::Batch { nice } => write!(f, "SCHED_BATCH nice {nice}"),
            Self::Idle => f.write_str("SCHED_IDLE"),
            Self::Deadline => f.write_str("SCHED_DEADLINE"),
        }
    }
}

/// `pid`'s policy, from `/proc/<pid>/stat` (nice: field 19, rt_priority:
/// 40, policy: 41).
pub fn policy_of(pid: u32) -> Option<Policy> {
    policy_in_stat(&std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?)
}

fn policy_in_stat(stat: &str) -> Option<Policy> {
    // fields after the parenthesised name start at field 3 (the state)
    let fields: Vec<&str> = stat[stat.rfind(')')? + 1..].split_whitespace().collect();
    let field = |n: usize| fields.get(n - 3).copied();
    let nice: i32 = field(19)?.parse().ok()?;
    let priority: u32 = field(40)?.parse().ok()?;
    Some(match field(41)?.parse::<u32>().ok()? {
        0 => Policy::Other { nice },
        1 => Policy::Fifo { priority },
        2 => Policy::RoundRobin { priority },
        3 => Policy::Batch { nice },
        5 => Policy::Idle,
        6 => Policy::Deadline,
        _ => return None,
    })
}

/// What each stage of a run got, read once every stage was running.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct SchedulingReport {
    pub plant: String,
    pub camera: String,
    pub estimator: String,
    pub controller: String,
    /// Whether the loop stages (plant, estimator, controller) ran under a
    /// real-time policy.
    pub realtime: bool,
    /// How to get it, where they did not.
    pub how_to_get_realtime: Option<String>,
}

impl SchedulingReport {
    /// From each stage's policy (`STAGES` order; `None`: not readable).
    pub fn of(policies: [Option<Policy>; 4]) -> Self {
        let name = |p: Option<Policy>| p.map_or("unknown".to_string(), |p| p.to_string());
        let realtime = [0, 2, 3].iter().all(|&i| policies[i].is_some_and(Policy::realtime));
        Self {
            plant: name(policies[0]),
            camera: name(policies[1]),
            estimator: name(policies[2]),
            controller: name(policies[3]),
            realtime,
            how_to_get_realtime: (!realtime).then(|| REALTIME_HINT.to_string()),
        }
    }
}

impl std::fmt::Display for SchedulingReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "plant {}, camera {}, estimator {}, controller {}",
            self.plant, self.camera, self.estimator, self.controller
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rtprio_limit_is_read_from_the_limits_table() {
        let table = "Limit                     Soft Limit           Hard Limit           Units\n\
                     Max nice priority         0                    0\n\
                     Max realtime priority     40                   60\n\
                     Max realtime timeout      unlimited            unlimited            us\n";
        assert_eq!(rtprio_in_limits(table), Some(40));
        assert_eq!(rtprio_in_limits(&table.replace("40  ", "unlimited")), Some(255));
        assert_eq!(rtprio_in_limits("Max nice priority 0 0\n"), None);
        assert!(rtprio_limit().is_some(), "this machine's /proc/self/limits");
    }

    #[test]
    fn a_policy_is_read_from_a_stat_line() {
        // a name with spaces and parentheses; nice (19) 10, rt_priority (40), policy (41)
        let mut fields: Vec<String> = (3..=52).map(|n| n.to_string()).collect();
        let mut line = |nice: &str, prio: &str, policy: &str| {
            fields[19 - 3] = nice.into();
            fields[40 - 3] = prio.into();
            fields[41 - 3] = policy.into();
            format!("123 (a (b) c) {}", fields.join(" "))
        };
        assert_eq!(policy_in_stat(&line("10", "0", "0")), Some(Policy::Other { nice: 10 }));
        assert_eq!(policy_in_stat(&line("0", "50", "1")), Some(Policy::Fifo { priority: 50 }));
        assert_eq!(policy_in_stat(&line("0", "0", "5")), Some(Policy::Idle));
        assert_eq!(policy_in_stat(&line("0", "0", "9")), None);
        assert_eq!(Policy::Other { nice: 10 }.to_string(), "SCHED_OTHER nice 10");
        // this process: whatever it runs under, it is read
        assert!(policy_of(std::process::id()).is_some());
    }

    #[test]
    fn the_report_says_how_to_get_fifo_only_without_it() {
        let fifo = Some(Policy::Fifo { priority: 50 });
        let other = Some(Policy::Other { nice: 0 });
        let r = SchedulingReport::of([fifo, Some(Policy::Idle), fifo, fifo]);
        assert!(r.realtime && r.how_to_get_realtime.is_none(), "{r:?}");
        let r = SchedulingReport::of([other, Some(Policy::Idle), other, other]);
        assert!(!r.realtime && r.how_to_get_realtime.as_ref().is_some_and(|h| h.contains("rtprio")), "{r:?}");
        assert_eq!(
            r.to_string(),
            "plant SCHED_OTHER, camera SCHED_IDLE, estimator SCHED_OTHER, controller SCHED_OTHER"
        );
        // one loop stage without it is not a real-time loop
        assert!(!SchedulingReport::of([fifo, None, other, fifo]).realtime);
    }
}
