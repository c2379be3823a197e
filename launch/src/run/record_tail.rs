//! Where the episode is: the last step the simulator recorded, read while the team runs.

use episode::recording::{Leniency, RecordLines};
use std::path::Path;

/// The last step number in the record at `path`, read from its tail so that it stays cheap
/// on a long run. Used to say at which step a robot died, and to tie memory samples to steps.
///
/// It reads a small tail first (a team of 20 writes lines of about 4 kB, one of 100 about
/// 20 kB) and a larger one only if that holds no whole line. The small read, once a second
/// for the memory samples, stays below glibc's mmap threshold: a 256 kB read raises the
/// threshold and stays in the launcher's heap, which a soak then reports as growth.
pub fn last_recorded_step(path: &Path) -> Option<u64> {
    use std::io::{Read, Seek, SeekFrom};
    const TAILS: [u64; 2] = [64 * 1024, 1024 * 1024];
    let mut file = std::fs::File::open(path).ok()?;
    let len = file.metadata().ok()?.len();
    let origin = path.display().to_string();
    let mut tail = Vec::new();
    TAILS.iter().find_map(|&size| {
        let start = len.saturating_sub(size);
        file.seek(SeekFrom::Start(start)).ok()?;
        tail.clear();
        file.read_to_end(&mut tail).ok()?;
        let lines = whole_lines(&tail, start == 0);
        RecordLines::new(lines, origin.as_str(), Leniency::SkipBad)
            .filter_map(Result::ok)
            .last()
            .map(|r| r.step)
    })
}

/// The whole lines of a record's `tail`: from the first line that begins in it (all of it
/// when it is the record's start) to its last newline (a line after that is still being
/// written, or was cut).
fn whole_lines(tail: &[u8], starts_the_record: bool) -> &[u8] {
    let end = tail.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let begin = match starts_the_record {
        true => 0,
        false => tail[..end]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(end, |i| i + 1),
    };
    &tail[begin..end]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three steps as world-sim writes them, a blank line, and a fourth cut by a crash.
    const RECORD: &str = r#"{"step": 0, "covered": 1, "greedy_covered": 1, "missing": [], "late": 0, "team_latency_us": 1, "robots": [], "actions": []}
{"step": 1, "covered": 1, "greedy_covered": 1, "missing": [], "late": 0, "team_latency_us": 1, "robots": [], "actions": []}

{"step": 2, "covered": 1, "greedy_covered": 1, "missing": [], "late": 0, "team_latency_us": 1, "robots": [], "actions": []}
{"step": 3, "covered": 4"#;

    #[test]
    fn last_step_skips_a_cut_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.jsonl");
        std::fs::write(&path, RECORD).unwrap();
        assert_eq!(last_recorded_step(&path), Some(2));
        assert_eq!(last_recorded_step(&dir.path().join("none")), None);
    }

    #[test]
    fn last_step_of_lines_longer_than_the_small_tail() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.jsonl");
        let padding = "x".repeat(100 * 1024);
        let line = |step: u64| {
            format!(
                "{{\"step\": {step}, \"covered\": 1, \"greedy_covered\": 1, \"missing\": [], \"late\": 0, \"team_latency_us\": 1, \"robots\": [], \"actions\": [], \"pad\": \"{padding}\"}}\n"
            )
        };
        std::fs::write(&path, format!("{}{}", line(7), line(8))).unwrap();
        assert_eq!(last_recorded_step(&path), Some(8));
    }
}
