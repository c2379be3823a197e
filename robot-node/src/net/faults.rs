//! Faults injected on the links between hosts, to see how a team degrades on a real radio:
//! messages lost at random, messages delayed, a host cut off from the others for a span of
//! steps. Only the robot-to-robot links over zenoh are faulted (in a deployment there is no
//! simulator, so world-sim's links stay whole).
//!
//! A lost or partitioned message is not sent (and counted as sent and dropped); a delayed one
//! is held by the receiver until its time. Either way the hop deadline decides, as for any
//! message that is late.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::ops::Range;
use std::str::FromStr;
use std::time::Duration;
use wire::Hosts;

/// A host cut off from every other host during steps `steps` (its own robots still talk).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Partition {
    pub host: u32,
    pub steps: Range<u64>,
}

impl FromStr for Partition {
    type Err = String;

    /// `HOST:FROM..TO`, steps FROM included and TO excluded.
    fn from_str(s: &str) -> Result<Partition, String> {
        let bad = || format!("`{s}` is not HOST:FROM..TO (for instance 1:50..100)");
        let (host, steps) = s.split_once(':').ok_or_else(bad)?;
        let (from, to) = steps.split_once("..").ok_or_else(bad)?;
        let host = host.trim().parse().map_err(|_| bad())?;
        let (from, to): (u64, u64) = (
            from.trim().parse().map_err(|_| bad())?,
            to.trim().parse().map_err(|_| bad())?,
        );
        if from >= to {
            return Err(format!("`{s}`: the steps {from}..{to} are empty"));
        }
        Ok(Partition {
            host,
            steps: from..to,
        })
    }
}

/// `--link-loss`: a probability in 0..=1.
pub fn loss_probability(s: &str) -> Result<f64, String> {
    s.parse::<f64>()
        .map_err(|_| format!("`{s}` is not a number"))
        .and_then(checked_probability)
}

/// `p`, if it is a probability (0..=1).
pub fn checked_probability(p: f64) -> Result<f64, String> {
    if (0.0..=1.0).contains(&p) {
        Ok(p)
    } else {
        Err(format!("{p} is not a probability between 0 and 1"))
    }
}

/// What the links between hosts do to a robot's messages.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LinkFaults {
    /// Each message to a robot of another host is lost with this probability.
    pub loss: f64,
    /// Each message from a robot of another host arrives this much later.
    pub delay: Duration,
    pub partitions: Vec<Partition>,
}

/// The fault flags of a robot (and of `launch`, which gives them to every robot).
#[derive(clap::Args, Clone, Debug, Default, PartialEq)]
pub struct LinkFaultArgs {
    /// Fault injection between hosts: each message to a robot of another host is lost with
    /// probability P, drawn from the run's seed (--seed).
    #[arg(long, value_name = "P", value_parser = loss_probability)]
    pub link_loss: Option<f64>,
    /// Fault injection between hosts: each message from a robot of another host arrives D ms
    /// late.
    #[arg(long, value_name = "D")]
    pub link_delay_ms: Option<u64>,
    /// Fault injection between hosts: host HOST is cut off from the others during steps
    /// FROM..TO (repeatable).
    #[arg(long, value_name = "HOST:FROM..TO")]
    pub partition: Vec<Partition>,
}

impl LinkFaultArgs {
    pub fn faults(&self) -> LinkFaults {
        LinkFaults {
            loss: self.link_loss.unwrap_or(0.0),
            delay: Duration::from_millis(self.link_delay_ms.unwrap_or(0)),
            partitions: self.partition.clone(),
        }
    }
}

impl LinkFaults {
    pub fn is_none(&self) -> bool {
        self.loss == 0.0 && self.delay.is_zero() && self.partitions.is_empty()
    }

    /// Whether `host` is cut off at `step`.
    fn cut(&self, host: u32, step: u64) -> bool {
        self.partitions
            .iter()
            .any(|p| p.host == host && p.steps.contains(&step))
    }
}

/// A robot's draw of the faults of its outgoing messages.
pub struct FaultyLinks {
    faults: LinkFaults,
    hosts: Hosts,
    me: u32,
    rng: ChaCha8Rng,
}

impl FaultyLinks {
    /// Robot `me`'s links in a team over `hosts`; losses are drawn from a stream of `seed`
    /// of its own, so a run is reproducible.
    pub fn new(faults: LinkFaults, hosts: Hosts, me: u32, seed: u64) -> FaultyLinks {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6c69_6e6b_6c6f_7373);
        rng.set_stream(u64::from(me));
        FaultyLinks {
            faults,
            hosts,
            me,
            rng,
        }
    }

    /// Whether the message of `step` to robot `to` (of another host) is dropped.
    pub fn drops(&mut self, step: u64, to: u32) -> bool {
        let (mine, theirs) = (self.hosts.host_of(self.me), self.hosts.host_of(to));
        if mine != theirs && (self.faults.cut(mine, step) || self.faults.cut(theirs, step)) {
            return true;
        }
        self.faults.loss > 0.0 && self.rng.random_bool(self.faults.loss)
    }

    /// How long a message from another host is held before it is delivered.
    pub fn delay(&self) -> Duration {
        self.faults.delay
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partitions_parse_and_cut_only_across_hosts() {
        assert_eq!(
            "1:50..100".parse(),
            Ok(Partition {
                host: 1,
                steps: 50..100
            })
        );
        for bad in ["1", "1:50", "x:1..2", "1:5..5", "1:9..3"] {
            assert!(bad.parse::<Partition>().is_err(), "{bad}");
        }
        let faults = LinkFaults {
            partitions: vec!["1:10..20".parse().unwrap()],
            ..LinkFaults::default()
        };
        let hosts = Hosts::new(2).unwrap();
        let mut robot_0 = FaultyLinks::new(faults.clone(), hosts, 0, 7);
        assert!(!robot_0.drops(9, 1) && robot_0.drops(10, 1) && robot_0.drops(19, 3));
        assert!(!robot_0.drops(20, 1));
        assert!(!robot_0.drops(15, 2), "host 0's own robots still talk");
        let mut robot_1 = FaultyLinks::new(faults, hosts, 1, 7);
        assert!(robot_1.drops(15, 0) && !robot_1.drops(15, 3));
    }

    #[test]
    fn losses_follow_the_probability_and_the_seed() {
        let faults = LinkFaults {
            loss: 0.2,
            ..LinkFaults::default()
        };
        let hosts = Hosts::new(2).unwrap();
        let draw = |seed| {
            let mut links = FaultyLinks::new(faults.clone(), hosts, 0, seed);
            (0..10_000).map(|s| links.drops(s, 1)).collect::<Vec<_>>()
        };
        let lost = draw(3).iter().filter(|&&d| d).count();
        assert!((1_700..2_300).contains(&lost), "{lost} of 10000");
        assert_eq!(draw(3), draw(3));
        assert_ne!(draw(3), draw(4));
        assert!(loss_probability("1.5").is_err() && loss_probability("0.05") == Ok(0.05));
    }
}
