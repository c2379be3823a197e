//! The team clock: how robots agree on the step without a simulator numbering it.
//!
//! Every robot is given the same epoch and period; step `k` is the slot that begins at
//! `epoch + k * period` of the wall clock (`CLOCK_REALTIME`), so robots whose clocks are kept
//! in sync (chrony or PTP, see `docs/sensors.md`) start the same step together and their
//! neighbour messages, tagged with it, match. Clocks are never exactly in sync, and a
//! process is not always woken on time: a robot may begin a slot up to half of it late and
//! still play it, since its neighbours wait for its messages until the slot's exchanges end,
//! nine tenths into the slot ([`TeamClock::exchanges_end`],
//! [`crate::Neighbourhood::with_team_clock`]); later than that, it skips the slot and says
//! so, since its neighbours have moved on.

use crate::sensor::{Sensed, Sensor, SensorError};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use tracking::RobotId;

/// A team clock that cannot be set up as asked.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum ClockError {
    #[error("the team clock's period must be above 0")]
    ZeroPeriod,
    #[error("the team clock's skew bound {0} must be a fraction of the period in (0, 0.5)")]
    Skew(f64),
}

/// The slots of one team, read off this machine's wall clock.
#[derive(Clone, Debug)]
pub struct TeamClock {
    epoch: SystemTime,
    period: Duration,
    skew: Duration,
    /// The latest wall-clock reading, to notice a clock that jumps back.
    latest: Option<SystemTime>,
}

/// A slot this robot cannot play.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum MissedSlot {
    #[error("slot {slot} began {late:?} ago, past half the slot: skipped")]
    Late { slot: u64, late: Duration },
    #[error("slot {slot} lies beyond the wall clock's range: skipped")]
    OutOfRange { slot: u64 },
}

impl MissedSlot {
    pub fn slot(&self) -> u64 {
        match *self {
            MissedSlot::Late { slot, .. } | MissedSlot::OutOfRange { slot } => slot,
        }
    }
}

impl TeamClock {
    /// Slots of `period` from `epoch_unix_ms` (milliseconds since the Unix epoch), a robot
    /// tolerating clocks `skew_fraction` of a period apart.
    pub fn new(
        epoch_unix_ms: u64,
        period: Duration,
        skew_fraction: f64,
    ) -> Result<TeamClock, ClockError> {
        if period.is_zero() {
            return Err(ClockError::ZeroPeriod);
        }
        if !(skew_fraction > 0.0 && skew_fraction < 0.5) {
            return Err(ClockError::Skew(skew_fraction));
        }
        Ok(TeamClock {
            epoch: UNIX_EPOCH + Duration::from_millis(epoch_unix_ms),
            period,
            skew: period.mul_f64(skew_fraction),
            latest: None,
        })
    }

    /// How far apart the team's clocks may be: how much longer a robot waits for its
    /// neighbours' first message of a step.
    pub fn skew(&self) -> Duration {
        self.skew
    }

    /// How late a robot may begin a slot and still play it: half the slot.
    pub fn latest_start(&self) -> Duration {
        self.period / 2
    }

    /// When the exchanges of slot `slot` end: a tenth of the slot before its end, which is
    /// left for deciding and acting within the slot. `None` beyond the wall clock's range.
    pub fn exchanges_end(&self, slot: u64) -> Option<SystemTime> {
        self.slot_start(slot)?.checked_add(self.period.mul_f64(0.9))
    }

    pub fn period(&self) -> Duration {
        self.period
    }

    /// When slot `slot` begins; `None` beyond what the wall clock can represent.
    pub fn slot_start(&self, slot: u64) -> Option<SystemTime> {
        let since = self.period.as_nanos().checked_mul(u128::from(slot))?;
        let since = Duration::from_nanos(u64::try_from(since).ok()?);
        self.epoch.checked_add(since)
    }

    /// The slot in progress at `now`; `None` before the epoch.
    pub fn slot_at(&self, now: SystemTime) -> Option<u64> {
        let since = now.duration_since(self.epoch).ok()?;
        Some((since.as_nanos() / self.period.as_nanos()) as u64)
    }

    /// Blocks until slot `slot` begins. A slot that began more than half a slot ago is
    /// missed; a wall clock that went back is said (the wait then lasts until the slot comes
    /// round again on the clock as it now reads).
    pub fn wait_for(&mut self, slot: u64) -> Result<(), MissedSlot> {
        let start = self
            .slot_start(slot)
            .ok_or(MissedSlot::OutOfRange { slot })?;
        loop {
            let now = self.read();
            match start.duration_since(now) {
                Ok(left) if !left.is_zero() => std::thread::sleep(left),
                _ => {
                    let late = now.duration_since(start).unwrap_or_default();
                    return match late <= self.latest_start() {
                        true => Ok(()),
                        false => Err(MissedSlot::Late { slot, late }),
                    };
                }
            }
        }
    }

    /// The wall clock, warning when it reads earlier than it did before.
    fn read(&mut self) -> SystemTime {
        let now = SystemTime::now();
        if let Some(back) = self.latest.and_then(|l| l.duration_since(now).ok())
            && back > Duration::from_millis(1)
        {
            tracing::warn!("the wall clock went back by {back:?}: slots wait for it");
        }
        self.latest = Some(self.latest.map_or(now, |l| l.max(now)));
        now
    }
}

/// The team clock's flags, shared by `robot-node` and the launcher.
#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct TeamClockArgs {
    /// The team clock's epoch, in milliseconds since the Unix epoch: step k begins at
    /// epoch + k * period on every robot's wall clock (with --clock-period-ms).
    #[arg(long = "clock-epoch-ms", value_name = "MS", requires = "period_ms")]
    pub epoch_ms: Option<u64>,
    /// The team clock's period, in milliseconds (above 0).
    #[arg(long = "clock-period-ms", value_name = "MS", requires = "epoch_ms")]
    pub period_ms: Option<u64>,
    /// How far apart the robots' clocks may be, as a fraction of the period in (0, 0.5).
    #[arg(long = "clock-skew", value_name = "FRACTION", default_value_t = DEFAULT_SKEW)]
    pub skew: f64,
}

/// The skew a team clock tolerates unless told otherwise: a tenth of the period.
pub const DEFAULT_SKEW: f64 = 0.1;

impl Default for TeamClockArgs {
    fn default() -> TeamClockArgs {
        TeamClockArgs {
            epoch_ms: None,
            period_ms: None,
            skew: DEFAULT_SKEW,
        }
    }
}

impl TeamClockArgs {
    /// The clock the flags describe, if they describe one.
    pub fn clock(&self) -> Result<Option<TeamClock>, ClockError> {
        match (self.epoch_ms, self.period_ms) {
            (Some(epoch), Some(period)) => {
                TeamClock::new(epoch, Duration::from_millis(period), self.skew).map(Some)
            }
            _ => Ok(None),
        }
    }

    /// The flags, as a robot's command line takes them.
    pub fn args(&self) -> Vec<String> {
        match (self.epoch_ms, self.period_ms) {
            (Some(epoch), Some(period)) => vec![
                format!("--clock-epoch-ms={epoch}"),
                format!("--clock-period-ms={period}"),
                format!("--clock-skew={}", self.skew),
            ],
            _ => Vec::new(),
        }
    }
}

/// A sensor whose step-`k` reading is delivered when slot `k` begins (a replayed log on the
/// team clock); readings whose slots were missed are skipped with a warning (one for a run
/// of them, as when a respawned robot catches up with its team).
pub struct ClockedSensor<S> {
    robot: RobotId,
    sensor: S,
    clock: TeamClock,
    last_slot: Option<u64>,
}

impl<S> ClockedSensor<S> {
    /// Robot `robot`'s readings from `sensor`, each delivered at its slot of `clock`.
    pub fn new(robot: RobotId, sensor: S, clock: TeamClock) -> ClockedSensor<S> {
        ClockedSensor {
            robot,
            sensor,
            clock,
            last_slot: None,
        }
    }
}

impl<S: Sensor> Sensor for ClockedSensor<S> {
    fn next(&mut self) -> Result<Option<Sensed>, SensorError> {
        let mut skipped: Option<(MissedSlot, u64)> = None;
        while let Some(sensed) = self.sensor.next()? {
            let slot = sensed.reading.detections.step;
            match self.clock.wait_for(slot) {
                Ok(()) => {
                    self.last_slot = Some(slot);
                    if let Some((first, count)) = skipped.filter(|&(_, count)| count > 1) {
                        tracing::warn!(
                            robot = self.robot,
                            "skipped {count} slots from slot {} on, to catch up",
                            first.slot()
                        );
                    }
                    return Ok(Some(Sensed {
                        received: Instant::now(),
                        ..sensed
                    }));
                }
                Err(missed) => match &mut skipped {
                    None => {
                        tracing::warn!(robot = self.robot, "{missed}");
                        skipped = Some((missed, 1));
                    }
                    Some((_, count)) => *count += 1,
                },
            }
        }
        if let Some((first, count)) = skipped.filter(|&(_, count)| count > 1) {
            tracing::warn!(
                robot = self.robot,
                "skipped the last {count} slots, from slot {} on",
                first.slot()
            );
        }
        // The stream ends with the last slot played, not before: whoever records the
        // robot's last action has that slot to take it.
        if let Some(last) = self.last_slot {
            let _ = self.clock.wait_for(last + 1);
        }
        Ok(None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slots_count_periods_from_the_epoch() {
        let clock = TeamClock::new(1_000, Duration::from_millis(100), 0.1).unwrap();
        let at = |ms| UNIX_EPOCH + Duration::from_millis(ms);
        assert_eq!(clock.slot_at(at(999)), None);
        assert_eq!(clock.slot_at(at(1_000)), Some(0));
        assert_eq!(clock.slot_at(at(1_099)), Some(0));
        assert_eq!(clock.slot_at(at(1_100)), Some(1));
        assert_eq!(clock.slot_start(7), Some(at(1_700)));
        assert_eq!(clock.slot_start(u64::MAX), None);
        assert_eq!(clock.skew(), Duration::from_millis(10));
    }

    #[test]
    fn a_slot_long_past_is_missed_and_a_coming_one_waited_for() {
        let now_ms = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .unwrap()
            .as_millis() as u64;
        let mut clock = TeamClock::new(now_ms - 1_000, Duration::from_millis(10), 0.2).unwrap();
        let MissedSlot::Late { slot, late } = clock.wait_for(3).unwrap_err() else {
            panic!("slot 3 began a second ago");
        };
        assert_eq!(slot, 3);
        assert!(late > Duration::from_millis(900));
        assert_eq!(
            clock.wait_for(u64::MAX),
            Err(MissedSlot::OutOfRange { slot: u64::MAX })
        );
        let next = clock.slot_at(SystemTime::now()).unwrap() + 2;
        // On time or (on a loaded machine) late, it returns once the slot has begun.
        let _ = clock.wait_for(next);
        assert!(clock.slot_at(SystemTime::now()).unwrap() >= next);
    }

    #[test]
    fn bad_settings_are_refused() {
        assert_eq!(
            TeamClock::new(0, Duration::ZERO, 0.1).unwrap_err(),
            ClockError::ZeroPeriod
        );
        assert!(TeamClock::new(0, Duration::from_millis(5), 0.5).is_err());
        assert!(TeamClock::new(0, Duration::from_millis(5), 0.0).is_err());
        assert!(TeamClock::new(0, Duration::from_millis(5), f64::NAN).is_err());
    }
}
