//! `cpu_affinity`: the CPUs the live node's threads may run on, as ros2_control's
//! `cpu_affinity` or `taskset`. Applied once at start-up, before the DDS participant exists, to
//! every thread of the process; threads started later (RustDDS's event loop, the input thread,
//! the recorder) inherit it from the thread that starts them.
//!
//! Why: with the node on one CPU, RustDDS's event loop wakes the input thread (and the input
//! thread the event loop) on the CPU that is already awake instead of an idle one; on the
//! development VM that took ~10 % off the median latency (docs/benchmarks.md).

/// The affinity could not be applied; names the CPUs asked for and the ones available.
#[derive(Debug, thiserror::Error)]
pub enum AffinityError {
    #[error(
        "cpu_affinity {asked:?}: CPU {cpu} is not available to this process (allowed: {allowed:?})"
    )]
    Unavailable {
        asked: Vec<usize>,
        cpu: usize,
        allowed: Vec<usize>,
    },
    #[error("cpu_affinity {asked:?}: {message}")]
    System { asked: Vec<usize>, message: String },
    #[error("cannot read this process's CPU affinity: {0}")]
    Query(String),
}

/// Restricts every thread of this process to `cpus`; empty: leaves the affinity as it is.
pub fn pin_process_threads(cpus: &[usize]) -> Result<(), AffinityError> {
    if cpus.is_empty() {
        return Ok(());
    }
    imp::pin_process_threads(cpus)
}

/// The CPUs this thread may run on (for checks and the start-up log line).
pub fn allowed_cpus() -> Result<Vec<usize>, AffinityError> {
    imp::allowed_cpus()
}

#[cfg(target_os = "linux")]
mod imp {
    use super::AffinityError;
    use nix::sched::{CpuSet, sched_getaffinity, sched_setaffinity};
    use nix::unistd::Pid;

    pub fn allowed_cpus() -> Result<Vec<usize>, AffinityError> {
        let set =
            sched_getaffinity(Pid::from_raw(0)).map_err(|e| AffinityError::Query(e.to_string()))?;
        Ok((0..CpuSet::count())
            .filter(|&c| set.is_set(c).unwrap_or(false))
            .collect())
    }

    pub fn pin_process_threads(cpus: &[usize]) -> Result<(), AffinityError> {
        let system = |message: String| AffinityError::System {
            asked: cpus.to_vec(),
            message,
        };
        let allowed = allowed_cpus()?;
        let mut set = CpuSet::new();
        for &cpu in cpus {
            // A CPU outside the process's allowed set (offline, or excluded by a cgroup or a
            // surrounding taskset) would make the kernel refuse the set or silently narrow it.
            if !allowed.contains(&cpu) {
                return Err(AffinityError::Unavailable {
                    asked: cpus.to_vec(),
                    cpu,
                    allowed,
                });
            }
            set.set(cpu)
                .map_err(|e| system(format!("CPU {cpu}: {e}")))?;
        }
        let tasks = std::fs::read_dir("/proc/self/task")
            .map_err(|e| system(format!("listing /proc/self/task: {e}")))?;
        for task in tasks {
            let task = task.map_err(|e| system(format!("listing /proc/self/task: {e}")))?;
            let Some(tid) = task
                .file_name()
                .to_str()
                .and_then(|s| s.parse::<i32>().ok())
            else {
                continue;
            };
            match sched_setaffinity(Pid::from_raw(tid), &set) {
                Ok(()) => {}
                // The thread ended between the listing and the call.
                Err(nix::errno::Errno::ESRCH) => {}
                Err(e) => return Err(system(format!("thread {tid}: {e}"))),
            }
        }
        Ok(())
    }
}

#[cfg(not(target_os = "linux"))]
mod imp {
    use super::AffinityError;

    pub fn allowed_cpus() -> Result<Vec<usize>, AffinityError> {
        Err(AffinityError::Query(
            "CPU affinity is only supported on Linux".into(),
        ))
    }

    pub fn pin_process_threads(cpus: &[usize]) -> Result<(), AffinityError> {
        Err(AffinityError::System {
            asked: cpus.to_vec(),
            message: "CPU affinity is only supported on Linux".into(),
        })
    }
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;

    #[test]
    fn an_unavailable_cpu_is_refused_by_name() {
        let allowed = allowed_cpus().unwrap_or_default();
        let missing = (0..4096).find(|c| !allowed.contains(c)).unwrap_or(4095);
        let err = pin_process_threads(&[missing]).unwrap_err().to_string();
        assert!(
            err.contains(&format!("CPU {missing} is not available")),
            "{err}"
        );
    }

    #[test]
    fn an_empty_list_changes_nothing() {
        let before = allowed_cpus().unwrap_or_default();
        assert!(pin_process_threads(&[]).is_ok());
        assert_eq!(allowed_cpus().unwrap_or_default(), before);
    }
}
