//! The simulated hosts of a launch and the faults on the links between them: flags over the
//! launch file, checked before anything starts.

use super::flags::LaunchArgs;
use super::launch_file::LaunchFile;
use crate::plan::ConfigError;

/// The simulated hosts (1..=robots) and the faults between them, flags over the file.
pub(super) fn hosts_and_faults(
    args: &LaunchArgs,
    file: &LaunchFile,
    robots: u32,
) -> Result<(u32, robot_node::net::LinkFaultArgs), ConfigError> {
    let hosts = args
        .hosts
        .or(file.hosts.as_ref().map(|h| *h.get_ref()))
        .unwrap_or(1);
    if hosts == 0 || hosts > robots {
        return Err(ConfigError::Hosts { hosts, robots });
    }
    Ok((hosts, link_faults(args, file, hosts)?))
}

/// The link faults of the flags over those of the launch file; they need several hosts.
fn link_faults(
    args: &LaunchArgs,
    file: &LaunchFile,
    hosts: u32,
) -> Result<robot_node::net::LinkFaultArgs, ConfigError> {
    use robot_node::net::faults::checked_probability;
    let from_file = |key: &str, problem: String| {
        ConfigError::Faults(format!("launch file key `{key}`: {problem}"))
    };
    let link_loss = match (args.faults.link_loss, file.link_loss) {
        (Some(p), _) => Some(p),
        (None, Some(p)) => Some(checked_probability(p).map_err(|e| from_file("link_loss", e))?),
        (None, None) => None,
    };
    let partition = if args.faults.partition.is_empty() {
        file.partition
            .iter()
            .map(|p| p.parse().map_err(|e| from_file("partition", e)))
            .collect::<Result<Vec<_>, _>>()?
    } else {
        args.faults.partition.clone()
    };
    let faults = robot_node::net::LinkFaultArgs {
        link_loss,
        link_delay_ms: args.faults.link_delay_ms.or(file.link_delay_ms),
        partition,
    };
    if hosts <= 1 && !faults.faults().is_none() {
        return Err(ConfigError::Faults(
            "the link faults (--link-loss, --link-delay-ms, --partition) act between hosts: they need --hosts above 1".to_owned(),
        ));
    }
    if let Some(p) = faults.partition.iter().find(|p| p.host >= hosts) {
        return Err(ConfigError::Faults(format!(
            "--partition {}:{}..{}: there is no host {} among {hosts}",
            p.host, p.steps.start, p.steps.end, p.host
        )));
    }
    Ok(faults)
}
