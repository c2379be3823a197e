//! The JSON-lines record: one [`StepRecord`] per line.

use super::RecordingError;
use crate::serve::StepRecord;

/// Parses a JSON-lines record; `origin` names it in errors.
///
/// Blank lines are skipped. A last line without its newline that does not parse is a step
/// cut by a crash (the writer ends every line it completes with a newline) and is left out
/// with a warning; any other bad line is an error naming its number.
pub fn parse_json_lines(text: &str, origin: &str) -> Result<Vec<StepRecord>, RecordingError> {
    let mut steps = Vec::new();
    let cut_tail = !text.is_empty() && !text.ends_with('\n');
    let count = text.lines().count();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let error = |message: String| RecordingError::Line {
            path: origin.to_owned(),
            line: i + 1,
            message,
        };
        let step: StepRecord = match serde_json::from_str(line) {
            Ok(step) => step,
            Err(e) if cut_tail && i + 1 == count => {
                tracing::warn!(
                    "record {origin} line {}: a cut last line left out ({e})",
                    i + 1
                );
                break;
            }
            Err(e) => return Err(error(format!("not a step record: {e}"))),
        };
        step.check().map_err(error)?;
        steps.push(step);
    }
    Ok(steps)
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
}
