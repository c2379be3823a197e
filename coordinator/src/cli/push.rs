//! `coordinator push` and `coordinator keygen`: the command-line side of pushing (signed)
//! weights into a running team.

use super::CliError;
use crate::push::{PushError, PushOutcome};
use models::signing::TeamKey;
use std::path::{Path, PathBuf};
use std::time::Duration;
use wire::RunName;

/// Arguments of `coordinator push`.
#[derive(Debug, clap::Args)]
pub struct PushArgs {
    /// The bundle to push.
    #[arg(long)]
    weights: PathBuf,
    /// The running team's run name.
    #[arg(long)]
    run: RunName,
    /// The version to announce (default: one above the newest the team knows).
    #[arg(long)]
    version: Option<u32>,
    /// Sign the bundle with this team key (`coordinator keygen`); a team given the public
    /// half rejects unsigned bundles.
    #[arg(long, value_name = "FILE")]
    key: Option<PathBuf>,
    /// The step from which the team switches to the bundle: for a team on a team clock,
    /// with no world-sim to announce the switch (a future slot: step = floor((now - epoch) /
    /// period)). With world-sim, it announces the switch and this is not needed.
    #[arg(long, value_name = "STEP")]
    switch_at_step: Option<u64>,
    /// Push the file even if it does not parse as a bundle (to exercise the robots' own
    /// validation).
    #[arg(long)]
    unchecked: bool,
    /// Give up waiting for the team's answer after this long.
    #[arg(long, default_value_t = 10_000)]
    timeout_ms: u64,
    /// The zenoh network of a team spread over hosts (the robots of other hosts than this
    /// one get the bundle through it).
    #[command(flatten)]
    zenoh: wire::zenoh::ZenohEndpoints,
}

/// `coordinator push`: sends the bundle to the team and prints whether it switched.
pub(super) fn push(args: &PushArgs) -> Result<(), CliError> {
    let bytes = std::fs::read(&args.weights).map_err(|source| CliError::ReadWeights {
        path: args.weights.clone(),
        source,
    })?;
    if !args.unchecked {
        models::Bundle::from_bytes(&bytes).map_err(|source| CliError::NotABundle {
            path: args.weights.clone(),
            source,
        })?;
    }
    let key = args.key.as_deref().map(TeamKey::load).transpose()?;
    let session = match args.zenoh.is_set() {
        true => Some(wire::zenoh::open_session(&args.zenoh).map_err(PushError::Wire)?),
        false => None,
    };
    let run = &args.run;
    let outcome = crate::push::push(&crate::push::Push {
        run,
        bundle: &bytes,
        version: args.version,
        key: key.as_ref(),
        switch_at: args.switch_at_step,
        timeout: Duration::from_millis(args.timeout_ms),
        network: session.as_ref(),
    })?;
    match outcome {
        PushOutcome::Switched { version, step } => {
            println!("run {run}: the team uses weights version {version} from step {step}");
            Ok(())
        }
        PushOutcome::Rejected { version, robots } => Err(CliError::Rejected {
            run: run.to_string(),
            robots,
            version,
        }),
    }
}

/// `coordinator keygen`: writes OUT.key and OUT.pub, and says where.
pub(super) fn keygen(out: &Path) -> Result<(), CliError> {
    let (secret, public) = (out.with_extension("key"), out.with_extension("pub"));
    TeamKey::generate()?.save(&secret, &public)?;
    println!(
        "team key {} (keep it secret), public key {} (give it to every robot)",
        secret.display(),
        public.display()
    );
    Ok(())
}
