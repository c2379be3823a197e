//! How a binary shows an error: on one line, with its causes.

/// The error and its causes joined by ": ", leaving out a cause whose text the message before
/// it already shows (several library errors print their source themselves).
pub fn error_line(e: &dyn std::error::Error) -> String {
    let mut shown = String::new();
    let mut cause = Some(e);
    while let Some(e) = cause {
        let text = e.to_string();
        if !shown.contains(&text) {
            if !shown.is_empty() {
                shown.push_str(": ");
            }
            shown.push_str(&text);
        }
        cause = e.source();
    }
    shown
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("outer")]
    struct Outer(#[source] std::io::Error);

    #[derive(Debug, thiserror::Error)]
    #[error("reading x: {0}")]
    struct Repeats(#[source] std::io::Error);

    #[test]
    fn causes_follow_once() {
        let io = || std::io::Error::other("disk on fire");
        assert_eq!(error_line(&Outer(io())), "outer: disk on fire");
        assert_eq!(error_line(&Repeats(io())), "reading x: disk on fire");
    }
}
