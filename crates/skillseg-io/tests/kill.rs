//! A process killed (SIGKILL) while it writes files atomically leaves each file either as it
//! was or complete, never half written.
//!
//! The test runs this test binary again as the writer (selected by an environment variable),
//! kills it at varied moments, and checks the files it leaves.

use skillseg_io::write_atomic;
use std::path::Path;
use std::process::Command;
use std::time::Duration;

const WRITER_ENV: &str = "SKILLSEG_IO_KILL_WRITER_DIR";

/// Contents of version `n` of the file: large enough that writing it takes a while, and
/// self-describing, so a reader can tell a complete version from a torn one.
fn version(n: u64) -> Vec<u8> {
    let line = format!("version {n:08}\n");
    let mut bytes = line.repeat(200_000).into_bytes();
    bytes.extend_from_slice(format!("end {n:08}\n").as_bytes());
    bytes
}

/// The version a file holds, if it is complete.
fn complete_version(bytes: &[u8]) -> Option<u64> {
    let n: u64 = std::str::from_utf8(bytes.get(8..16)?).ok()?.parse().ok()?;
    (bytes == version(n)).then_some(n)
}

/// The writer: rewrites the file over and over until it is killed. Does nothing unless the
/// test below started it.
#[test]
fn writer_process() {
    let Some(directory) = std::env::var_os(WRITER_ENV) else {
        return;
    };
    let path = Path::new(&directory).join("report.txt");
    for n in 1.. {
        write_atomic(&path, |output| output.write_all(&version(n))).unwrap();
    }
}

#[cfg(unix)]
#[test]
fn a_killed_writer_leaves_the_old_file_or_the_new_one() {
    let directory = tempfile::tempdir().unwrap();
    let path = directory.path().join("report.txt");
    write_atomic(&path, |output| output.write_all(&version(0))).unwrap();
    let mut last = 0;
    for round in 0..12u64 {
        let mut child = Command::new(std::env::current_exe().unwrap())
            .args([
                "--exact",
                "writer_process",
                "--nocapture",
                "--test-threads=1",
            ])
            .env(WRITER_ENV, directory.path())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        // Kill at varied points of the write, sync and rename cycle.
        std::thread::sleep(Duration::from_millis(40 + 17 * round));
        child.kill().unwrap();
        child.wait().unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let Some(n) = complete_version(&bytes) else {
            panic!("round {round}: a torn file of {} bytes", bytes.len());
        };
        // Every writer starts again from version 1.
        assert!(
            n == last || n >= 1,
            "round {round}: version {n} after {last}"
        );
        last = n;
    }
    assert!(last >= 1, "the writers completed files between the kills");
    // Temporary files of killed writers may remain (hidden, named after the target); the
    // target itself is always whole.
    for entry in std::fs::read_dir(directory.path()).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        assert!(
            name == "report.txt" || (name.starts_with(".report.txt.") && name.ends_with(".tmp")),
            "{name}"
        );
    }
}
