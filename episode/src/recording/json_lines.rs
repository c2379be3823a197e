//! The JSON-lines record: one [`StepRecord`] per line, written whole and flushed line by
//! line ([`JsonLines`]), read one line at a time ([`RecordLines`]).
//!
//! This is the one reader of the format. world-sim's commands read a record strictly (a bad
//! line is an error, since a picture or an MCAP file of a damaged record would be wrong);
//! the launcher reads it leniently, leaving bad lines out, because it summarizes whatever a
//! run left behind, also a run whose simulator crashed. Both hold one line at a time, so a
//! long run's record is never all in memory.

use super::RecordingError;
use crate::StepRecord;
use std::io::{BufRead, Write};

/// The record as JSON lines on `W`: each line written whole, then flushed, so that a reader
/// tailing the record never sees half a line and a crash loses at most the step in progress.
pub struct JsonLines<W>(pub W);

impl<W: Write> JsonLines<W> {
    /// Appends `line`, the episode's next step.
    pub fn write_step(&mut self, line: &StepRecord) -> std::io::Result<()> {
        let mut bytes = serde_json::to_vec(line)?;
        bytes.push(b'\n');
        self.0.write_all(&bytes)?;
        self.0.flush()
    }
}

/// What a reader does with a line that is not a step record.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Leniency {
    /// A bad line is an error naming the record and the line. Only a last line without its
    /// newline that does not parse is left out, with a warning: it is a step cut by a crash
    /// (the writer ends every line it completes with a newline).
    Strict,
    /// A bad line (a step cut by a crash, or any other) is left out with a warning naming the
    /// record and the line, and counted ([`RecordLines::skipped`]).
    SkipBad,
}

/// The steps of a JSON-lines record, read line by line from `reader`; blank lines are
/// skipped. It ends after the first error it yields: a line rejected by [`Leniency::Strict`]
/// or a failed read.
pub struct RecordLines<R> {
    reader: R,
    origin: String,
    leniency: Leniency,
    /// The line being read, reused from line to line.
    line: Vec<u8>,
    /// Number of the last line read (from 1).
    number: usize,
    skipped: u64,
    done: bool,
}

impl<R: BufRead> RecordLines<R> {
    /// Reads `reader`; `origin` names the record in errors and warnings.
    pub fn new(reader: R, origin: impl Into<String>, leniency: Leniency) -> RecordLines<R> {
        RecordLines {
            reader,
            origin: origin.into(),
            leniency,
            line: Vec::new(),
            number: 0,
            skipped: 0,
            done: false,
        }
    }

    /// Lines left out so far because they were not a step record.
    pub fn skipped(&self) -> u64 {
        self.skipped
    }

    /// The error of the current line.
    fn line_error(&self, message: String) -> RecordingError {
        RecordingError::Line {
            path: self.origin.clone(),
            line: self.number,
            message,
        }
    }
}

/// Why a line is not a step record, and whether the JSON itself failed (rather than a check
/// of what it says).
enum BadLine {
    Json(String),
    Check(String),
}

impl BadLine {
    fn message(self) -> String {
        match self {
            BadLine::Json(m) | BadLine::Check(m) => m,
        }
    }
}

/// Parses one line and checks it (see [`StepRecord::check`]).
fn parse_line(line: &[u8]) -> Result<StepRecord, BadLine> {
    let step: StepRecord = serde_json::from_slice(line)
        .map_err(|e| BadLine::Json(format!("not a step record: {e}")))?;
    step.check().map_err(BadLine::Check)?;
    Ok(step)
}

impl<R: BufRead> Iterator for RecordLines<R> {
    type Item = Result<StepRecord, RecordingError>;

    fn next(&mut self) -> Option<Self::Item> {
        while !self.done {
            self.line.clear();
            match self.reader.read_until(b'\n', &mut self.line) {
                Ok(0) => self.done = true,
                Ok(_) => {}
                Err(source) => {
                    self.done = true;
                    let path = self.origin.clone();
                    return Some(Err(RecordingError::Read { path, source }));
                }
            }
            if self.done {
                break;
            }
            self.number += 1;
            if self.line.iter().all(u8::is_ascii_whitespace) {
                continue;
            }
            let bad = match parse_line(&self.line) {
                Ok(step) => return Some(Ok(step)),
                Err(bad) => bad,
            };
            // Only the last line can lack its newline.
            let cut = !self.line.ends_with(b"\n");
            match (self.leniency, bad) {
                (Leniency::Strict, BadLine::Json(message)) if cut => {
                    tracing::warn!(
                        "record {} line {}: a cut last line left out ({message})",
                        self.origin,
                        self.number
                    );
                    self.done = true;
                }
                (Leniency::Strict, bad) => {
                    self.done = true;
                    return Some(Err(self.line_error(bad.message())));
                }
                (Leniency::SkipBad, bad) => {
                    self.skipped += 1;
                    tracing::warn!(
                        "record {} line {}: left out, {}",
                        self.origin,
                        self.number,
                        bad.message()
                    );
                }
            }
        }
        None
    }
}

/// Parses a whole JSON-lines record strictly ([`Leniency::Strict`]); `origin` names it in
/// errors.
pub fn parse_json_lines(text: &str, origin: &str) -> Result<Vec<StepRecord>, RecordingError> {
    RecordLines::new(text.as_bytes(), origin, Leniency::Strict).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const LINE: &str = r#"{"step":0,"covered":1,"greedy_covered":2,"missing":[],"late":0,"team_latency_us":5.0,"robots":[],"actions":[0,4]}"#;

    #[test]
    fn old_lines_without_a_world_still_parse() {
        let steps = parse_json_lines(&format!("{LINE}\n\n{LINE}\n"), "r.jsonl").unwrap();
        assert_eq!(steps.len(), 2);
        assert_eq!(steps[0].world, None);
        assert_eq!(steps[0].time_unix_ns, 0);
    }

    #[test]
    fn a_bad_line_names_file_and_line() {
        let text = format!("{LINE}\n{{\"step\": \"x\"}}\n{LINE}\n");
        let err = parse_json_lines(&text, "r.jsonl").unwrap_err().to_string();
        assert!(err.starts_with("record r.jsonl line 2: "), "{err}");
    }

    #[test]
    fn a_bad_action_names_the_line() {
        let text = format!("{LINE}\n{}\n", LINE.replace("[0,4]", "[0,7]"));
        let err = parse_json_lines(&text, "r.jsonl").unwrap_err().to_string();
        assert!(
            err.contains("line 2") && err.contains("actions[1] is 7"),
            "{err}"
        );
    }

    #[test]
    fn a_cut_last_line_is_left_out_but_a_cut_middle_line_is_an_error() {
        let cut = &LINE[..40];
        let steps = parse_json_lines(&format!("{LINE}\n{cut}"), "r.jsonl").unwrap();
        assert_eq!(steps.len(), 1);
        let err = parse_json_lines(&format!("{LINE}\n{cut}\n"), "r.jsonl").unwrap_err();
        assert!(err.to_string().contains("line 2"), "{err}");
    }

    #[test]
    fn a_world_off_its_map_is_an_error() {
        let world = r#","world":{"width":10,"height":10,"move_length":2,"half_width":1,"communication_range":3.0,"robots":[[1,1],[2,2]],"targets":[[10,3]]}}"#;
        let line = format!("{}{world}", LINE.strip_suffix('}').unwrap());
        let err = parse_json_lines(&format!("{line}\n"), "r.jsonl")
            .unwrap_err()
            .to_string();
        assert!(err.contains("targets[0] = [10, 3]"), "{err}");
    }

    #[test]
    fn skipping_leaves_out_and_counts_every_bad_line() {
        let cut = &LINE[..40];
        let bad_action = LINE.replace("[0,4]", "[0,7]");
        let mut text = format!("{LINE}\n{cut}\n\n{bad_action}\n{LINE}\n").into_bytes();
        text.extend(b"\xff\n");
        text.extend(cut.as_bytes());
        let mut lines = RecordLines::new(&text[..], "r.jsonl", Leniency::SkipBad);
        let steps: Vec<StepRecord> = lines.by_ref().map(Result::unwrap).collect();
        assert_eq!(steps.len(), 2);
        assert_eq!(lines.skipped(), 4);
    }

    #[test]
    fn a_failed_read_names_the_record_and_ends_the_lines() {
        struct Failing;
        impl std::io::Read for Failing {
            fn read(&mut self, _: &mut [u8]) -> std::io::Result<usize> {
                Err(std::io::Error::other("disk gone"))
            }
        }
        let reader = std::io::BufReader::new(Failing);
        let mut lines = RecordLines::new(reader, "r.jsonl", Leniency::SkipBad);
        let err = lines.next().unwrap().unwrap_err().to_string();
        assert_eq!(err, "cannot read record r.jsonl: disk gone");
        assert!(lines.next().is_none());
    }
}
