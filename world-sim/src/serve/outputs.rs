//! Where a served episode's steps go as they are played: the record file (JSON lines, or
//! MCAP for a name ending in `.mcap`) and the live view.

use super::ServeError;
use episode::StepRecord;
use episode::recording::{self, JsonLines, McapRecord};
use episode::view::LiveView;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Something a served episode hands each step to, in order.
pub trait StepSink {
    /// Takes `line`, the episode's next step.
    fn step(&mut self, line: &StepRecord) -> Result<(), ServeError>;

    /// The episode is over (also after a failed step): completes what was written.
    fn finish(&mut self) -> Result<(), ServeError> {
        Ok(())
    }
}

impl<W: Write> StepSink for JsonLines<W> {
    fn step(&mut self, line: &StepRecord) -> Result<(), ServeError> {
        Ok(self.write_step(line)?)
    }
}

/// The record file of a served run; its errors name it.
pub(super) struct RecordFile {
    path: PathBuf,
    format: Format,
}

enum Format {
    Lines(JsonLines<File>),
    /// `None` once finished.
    Mcap(Option<Box<McapRecord<BufWriter<File>>>>),
}

impl RecordFile {
    /// Creates (or replaces) the record at `path`.
    pub fn create(path: &Path) -> Result<RecordFile, ServeError> {
        let named = |source| ServeError::RecordFile {
            path: path.to_owned(),
            source,
        };
        let file = File::create(path).map_err(named)?;
        let format = if recording::is_mcap_path(path) {
            let record = McapRecord::new(BufWriter::new(file))
                .map_err(|e| named(std::io::Error::other(e)))?;
            Format::Mcap(Some(Box::new(record)))
        } else {
            Format::Lines(JsonLines(file))
        };
        Ok(RecordFile {
            path: path.to_owned(),
            format,
        })
    }

    fn named(&self, source: std::io::Error) -> ServeError {
        ServeError::RecordFile {
            path: self.path.clone(),
            source,
        }
    }
}

impl StepSink for RecordFile {
    fn step(&mut self, line: &StepRecord) -> Result<(), ServeError> {
        let written = match &mut self.format {
            Format::Lines(lines) => lines.write_step(line),
            Format::Mcap(Some(record)) => record.write_step(line).map_err(std::io::Error::other),
            Format::Mcap(None) => Ok(()),
        };
        written.map_err(|e| self.named(e))
    }

    fn finish(&mut self) -> Result<(), ServeError> {
        let Format::Mcap(record) = &mut self.format else {
            return Ok(());
        };
        match record.take().map(|r| r.finish()) {
            Some(Err(e)) => Err(self.named(std::io::Error::other(e))),
            Some(Ok(mut out)) => out.flush().map_err(|e| self.named(e)),
            None => Ok(()),
        }
    }
}

impl StepSink for LiveView {
    fn step(&mut self, line: &StepRecord) -> Result<(), ServeError> {
        self.publish(line);
        Ok(())
    }

    fn finish(&mut self) -> Result<(), ServeError> {
        LiveView::finish(self);
        Ok(())
    }
}
