//! The logging set-up every binary of the workspace shares.

use tracing_subscriber::EnvFilter;

/// Logs to stderr in `tracing-subscriber`'s default format, filtered by `RUST_LOG`, or by
/// `default_filter` (e.g. `"warn"`, `"info"`) when `RUST_LOG` is unset or does not parse.
///
/// zenoh's own logs are kept to warnings by default (at info it prints every session it
/// opens and closes); `RUST_LOG` can ask for more.
///
/// Call it once, first thing in `main`; a second call (a global subscriber is already set)
/// changes nothing.
pub fn init(default_filter: &str) {
    let filter = EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| EnvFilter::new(format!("{default_filter},zenoh=warn")));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
}
