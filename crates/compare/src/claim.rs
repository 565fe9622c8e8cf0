//! Who is training a run: a sweep claims each run before it trains it with a lock file beside
//! the run file (`runs/LEARNER-seedK.lock`), so that sweeps over the same folder share its runs
//! instead of training one twice. Two processes on one machine can then work through one list
//! of runs, each taking the next run nobody holds, so that neither waits for the other's last
//! run of a step; array jobs on a shared file system can overlap without harm.
//!
//! A claim is given up when its run ends (written, or failed). One left behind by a process
//! that was killed is taken over: at once on the machine that made it (its process is gone),
//! and from any machine once it has not been refreshed for [`STALE_AFTER`] (its holder
//! refreshes it every [`REFRESH_EVERY`] while it trains). Two sweeps that take over the same
//! dead claim at the same instant may both train the run; the runs are deterministic, so they
//! write the same numbers, and only the time is lost.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

use serde::{Deserialize, Serialize};

/// How often a holder refreshes its claim (its file's modification time) while it trains.
pub const REFRESH_EVERY: Duration = Duration::from_secs(60);

/// A claim not refreshed for this long is taken to be a dead process's, whichever machine
/// made it: ten refreshes missed. A process paused for longer (`SIGSTOP` for a benchmark) on
/// another machine than the one it claimed from can lose its run to a second trainer.
pub const STALE_AFTER: Duration = Duration::from_secs(10 * 60);

/// What a claim file says: the process that holds the run, and since when.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Holder {
    /// Its process id, on `host`.
    pub pid: u32,
    /// The machine's name (`gethostname`).
    pub host: String,
    /// RFC 3339, UTC.
    pub since: String,
}

impl std::fmt::Display for Holder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "process {} on {} since {}",
            self.pid, self.host, self.since
        )
    }
}

/// A run this process holds; dropping it gives the run up (removes the file).
#[derive(Debug)]
pub struct Claim {
    path: PathBuf,
    refreshed: Instant,
}

/// The answer to [`claim`].
#[derive(Debug)]
pub enum Claimed {
    /// The run is this process's to train.
    Mine(Claim),
    /// A live process holds it (or one that stopped refreshing less than [`STALE_AFTER`] ago,
    /// on another machine).
    Held(Holder),
}

/// The claim file of the run whose run file is `run_path`.
pub fn path_of(run_path: &Path) -> PathBuf {
    run_path.with_extension("lock")
}

/// Claims the run whose run file is `run_path`, taking over a claim its holder left behind.
///
/// # Errors
/// A claim file that cannot be created, read or removed for another reason than its being
/// there (a read-only folder, say).
pub fn claim(run_path: &Path) -> std::io::Result<Claimed> {
    let path = path_of(run_path);
    let me = Holder {
        pid: std::process::id(),
        host: host_name(),
        since: humantime::format_rfc3339_seconds(SystemTime::now()).to_string(),
    };
    // Twice at most: once as it is, once after taking over a dead claim.
    for _ in 0..2 {
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
        {
            Ok(mut file) => {
                let text = serde_json::to_string(&me).expect("a holder serializes");
                if let Err(e) = file.write_all(text.as_bytes()) {
                    // An empty claim would hold the run for STALE_AFTER.
                    let _ = std::fs::remove_file(&path);
                    return Err(e);
                }
                return Ok(Claimed::Mine(Claim {
                    path,
                    refreshed: Instant::now(),
                }));
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(e),
        }
        match holder(&path)? {
            Some(holder) if !is_dead(&holder, &path, &me.host) => {
                return Ok(Claimed::Held(holder));
            }
            // Gone since, or dead: remove it and try again.
            _ => match std::fs::remove_file(&path) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(e),
            },
        }
    }
    // Someone else took it over between our removal and our creation.
    Ok(match holder(&path)? {
        Some(holder) => Claimed::Held(holder),
        None => Claimed::Held(Holder {
            pid: 0,
            host: "unknown".into(),
            since: "unknown".into(),
        }),
    })
}

/// The live holder of the run whose run file is `run_path`, if one holds it: what a plan shows
/// of runs in flight elsewhere.
pub fn live_holder(run_path: &Path) -> Option<Holder> {
    let path = path_of(run_path);
    let holder = holder(&path).ok()??;
    (!is_dead(&holder, &path, &host_name())).then_some(holder)
}

impl Claim {
    /// Refreshes the claim if [`REFRESH_EVERY`] has passed since it was last refreshed; cheap
    /// to call after every iteration. A failure is not the run's: at worst another machine
    /// takes over the claim after [`STALE_AFTER`] and trains the run to the same numbers.
    pub fn refresh(&mut self) {
        if self.refreshed.elapsed() >= REFRESH_EVERY {
            let touched = std::fs::OpenOptions::new()
                .write(true)
                .open(&self.path)
                .and_then(|f| f.set_modified(SystemTime::now()));
            if let Err(e) = touched {
                eprintln!("{}: cannot refresh the claim: {e}", self.path.display());
            }
            self.refreshed = Instant::now();
        }
    }
}

impl Drop for Claim {
    fn drop(&mut self) {
        match std::fs::remove_file(&self.path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => eprintln!("{}: cannot give up the claim: {e}", self.path.display()),
        }
    }
}

/// The holder a claim file names, None if there is no file. A file that does not parse (being
/// written this instant, or damaged) names an unknown holder, taken to be alive until the file
/// is [`STALE_AFTER`] old.
fn holder(path: &Path) -> std::io::Result<Option<Holder>> {
    match std::fs::read(path) {
        Ok(bytes) => Ok(Some(serde_json::from_slice(&bytes).unwrap_or(Holder {
            pid: 0,
            host: String::new(),
            since: "unknown".into(),
        }))),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e),
    }
}

/// Whether `holder`'s claim at `path` was left behind: its process is gone (on this machine,
/// `host`), or the file has not been refreshed for [`STALE_AFTER`].
fn is_dead(holder: &Holder, path: &Path, host: &str) -> bool {
    let age = std::fs::metadata(path)
        .and_then(|m| m.modified())
        .ok()
        .and_then(|t| t.elapsed().ok());
    if age.is_some_and(|age| age >= STALE_AFTER) {
        return true;
    }
    holder.host == host && holder.pid != 0 && !process_exists(holder.pid)
}

fn process_exists(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    let Ok(pid) = libc::pid_t::try_from(pid) else {
        return false;
    };
    // SAFETY: signal 0 sends nothing; it only asks whether the process exists. EPERM means
    // it does, under another user.
    let sent = unsafe { libc::kill(pid, 0) };
    sent == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}

/// This machine's name, as claims record it.
fn host_name() -> String {
    let mut buffer = [0u8; 256];
    // SAFETY: `gethostname` writes at most `buffer.len()` bytes into the buffer it is given.
    let status = unsafe { libc::gethostname(buffer.as_mut_ptr().cast(), buffer.len()) };
    if status != 0 {
        return "unknown".into();
    }
    let end = buffer.iter().position(|&b| b == 0).unwrap_or(buffer.len());
    String::from_utf8_lossy(&buffer[..end]).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("compare-claim-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir.join("gail-seed0.json")
    }

    fn write_claim(run: &Path, holder: &Holder) {
        std::fs::write(path_of(run), serde_json::to_string(holder).unwrap()).unwrap();
    }

    /// A process that has exited: its pid names no process (until the system reuses it).
    fn dead_pid() -> u32 {
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let pid = child.id();
        child.wait().unwrap();
        pid
    }

    #[test]
    fn a_claimed_run_is_held_until_its_claim_is_dropped() {
        let run = scratch("held");
        let Claimed::Mine(mine) = claim(&run).unwrap() else {
            panic!("a fresh run is free");
        };
        let on_file: Holder =
            serde_json::from_slice(&std::fs::read(path_of(&run)).unwrap()).unwrap();
        assert_eq!(on_file.pid, std::process::id());
        // Another live process's claim is held: the parent of this test process stands for one.
        let parent = std::os::unix::process::parent_id();
        drop(mine);
        assert!(!path_of(&run).exists(), "dropping a claim removes its file");
        let theirs = Holder {
            pid: parent,
            host: host_name(),
            since: "then".into(),
        };
        write_claim(&run, &theirs);
        match claim(&run).unwrap() {
            Claimed::Held(holder) => assert_eq!(holder, theirs),
            Claimed::Mine(_) => panic!("a live process's claim was taken"),
        }
        assert_eq!(live_holder(&run), Some(theirs));
    }

    #[test]
    fn a_dead_process_s_claim_on_this_machine_is_taken_over_at_once() {
        let run = scratch("dead");
        write_claim(
            &run,
            &Holder {
                pid: dead_pid(),
                host: host_name(),
                since: "then".into(),
            },
        );
        assert_eq!(live_holder(&run), None);
        assert!(matches!(claim(&run).unwrap(), Claimed::Mine(_)));
    }

    #[test]
    fn another_machine_s_claim_is_held_until_it_goes_unrefreshed() {
        let run = scratch("foreign");
        let theirs = Holder {
            pid: dead_pid(),
            host: "elsewhere".into(),
            since: "then".into(),
        };
        write_claim(&run, &theirs);
        assert!(
            matches!(claim(&run).unwrap(), Claimed::Held(_)),
            "its pid means nothing here"
        );
        let file = std::fs::OpenOptions::new()
            .write(true)
            .open(path_of(&run))
            .unwrap();
        file.set_modified(SystemTime::now() - STALE_AFTER - Duration::from_secs(1))
            .unwrap();
        assert!(matches!(claim(&run).unwrap(), Claimed::Mine(_)));
    }

    #[test]
    fn a_refreshed_claim_is_not_stale_and_a_damaged_one_waits_its_age() {
        let run = scratch("refresh");
        let Claimed::Mine(mut mine) = claim(&run).unwrap() else {
            panic!("a fresh run is free");
        };
        let lock = std::fs::OpenOptions::new()
            .write(true)
            .open(path_of(&run))
            .unwrap();
        lock.set_modified(SystemTime::now() - STALE_AFTER).unwrap();
        mine.refreshed -= REFRESH_EVERY;
        mine.refresh();
        let age = std::fs::metadata(path_of(&run))
            .unwrap()
            .modified()
            .unwrap()
            .elapsed()
            .unwrap();
        assert!(age < REFRESH_EVERY, "refreshed {age:?} ago");
        drop(mine);
        std::fs::write(path_of(&run), b"{\"pid\": 4").unwrap();
        assert!(
            matches!(claim(&run).unwrap(), Claimed::Held(_)),
            "a claim being written"
        );
        let lock = std::fs::OpenOptions::new()
            .write(true)
            .open(path_of(&run))
            .unwrap();
        lock.set_modified(SystemTime::now() - STALE_AFTER).unwrap();
        assert!(matches!(claim(&run).unwrap(), Claimed::Mine(_)));
    }
}
