//! How a team is spread over hosts: robot `id` lives on host `id % K`, world-sim on host 0.
//! Processes of one host talk over that host's iceoryx2 domain ([`RunName::on_host`]), those
//! of different hosts over zenoh.

use crate::RunName;
use crate::zenoh::ZenohEndpoints;
use tracking::RobotId;

/// world-sim's host.
pub const SIM_HOST: u32 = 0;

/// A team spread over `count` hosts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Hosts {
    count: u32,
}

impl Hosts {
    /// One host: everything over iceoryx2.
    pub const ONE: Hosts = Hosts { count: 1 };

    /// `count` hosts; `None` for zero.
    pub fn new(count: u32) -> Option<Hosts> {
        (count > 0).then_some(Hosts { count })
    }

    /// `count` hosts joined by the zenoh network `zenoh`: more than one host needs a network,
    /// and a network needs more than one host (on one host the team talks over iceoryx2).
    pub fn joined_by(count: u32, zenoh: &ZenohEndpoints) -> Result<Hosts, &'static str> {
        let hosts = Hosts::new(count).ok_or("--hosts must be at least 1")?;
        match (count > 1, zenoh.is_set()) {
            (true, false) => Err(
                "--hosts above 1 needs a zenoh network: --zenoh-connect, --zenoh-listen or --zenoh-config",
            ),
            (false, true) => Err(
                "the zenoh flags need --hosts above 1 (on one host the team talks over iceoryx2)",
            ),
            _ => Ok(hosts),
        }
    }

    pub fn count(self) -> u32 {
        self.count
    }

    /// The host robot `robot` lives on.
    pub fn host_of(self, robot: RobotId) -> u32 {
        robot % self.count
    }

    /// Whether robots `a` and `b` share a host (and so an iceoryx2 domain).
    pub fn same_host(self, a: RobotId, b: RobotId) -> bool {
        self.host_of(a) == self.host_of(b)
    }

    /// Robot `robot`'s run name, in its host's domain.
    pub fn domain_of(self, run: &RunName, robot: RobotId) -> RunName {
        run.on_host(self.host_of(robot))
    }

    /// The transports a team of `robots` uses between robots: `iceoryx2` on one host,
    /// `zenoh` when every robot has a host of its own, `iceoryx2+zenoh` in between.
    pub fn transport(self, robots: u32) -> &'static str {
        if self.count <= 1 {
            "iceoryx2"
        } else if self.count >= robots {
            "zenoh"
        } else {
            "iceoryx2+zenoh"
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robots_are_dealt_round_robin() {
        let hosts = Hosts::new(3).unwrap();
        assert_eq!(
            (0..7).map(|i| hosts.host_of(i)).collect::<Vec<_>>(),
            [0, 1, 2, 0, 1, 2, 0]
        );
        assert!(hosts.same_host(1, 4) && !hosts.same_host(1, 2));
        assert_eq!(Hosts::new(0), None);
        assert_eq!(Hosts::ONE.transport(10), "iceoryx2");
        assert_eq!(hosts.transport(10), "iceoryx2+zenoh");
        assert_eq!(Hosts::new(10).unwrap().transport(10), "zenoh");
    }
}
