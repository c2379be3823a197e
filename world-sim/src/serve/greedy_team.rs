//! A team inside world-sim's process that plays the centralized greedy on what the robots
//! perceive: an episode record without robot processes, to draw or to benchmark.

use super::{Received, ServeError, Team};
use std::time::{Duration, Instant};
use tracking::planner::greedy;
use tracking::{ActionReport, CoverageTable, Detections, Primitive, RobotConfig, RobotId};

/// Every robot takes the centralized greedy's choice over all observations. Its decision
/// and compute times are the greedy's time; it has no neighbours to wait for.
#[derive(Clone, Debug)]
pub struct GreedyTeam {
    /// How the robots perceive their detections.
    config: RobotConfig,
    step: u64,
    actions: Vec<Primitive>,
    compute: Duration,
}

impl GreedyTeam {
    /// A team of robots configured as `config`.
    pub fn new(config: RobotConfig) -> GreedyTeam {
        GreedyTeam {
            config,
            step: 0,
            actions: Vec::new(),
            compute: Duration::ZERO,
        }
    }
}

impl Team for GreedyTeam {
    fn observe(
        &mut self,
        step: u64,
        _weights_version: u32,
        detections: &[Detections],
        _groups: &[Vec<RobotId>],
    ) -> Result<(), ServeError> {
        let start = Instant::now();
        let observations = detections.iter().map(|d| d.perceive(&self.config).0);
        let table = CoverageTable::from_sets(observations.map(|o| o.coverage_sets()));
        self.actions = greedy(&table);
        self.compute = start.elapsed();
        self.step = step;
        Ok(())
    }

    fn collect(
        &mut self,
        step: u64,
        _deadline: Instant,
        actions: &mut [Option<Received>],
    ) -> Result<u32, ServeError> {
        let at = Instant::now();
        for (robot, (slot, &primitive)) in actions.iter_mut().zip(&self.actions).enumerate() {
            *slot = Some(Received {
                action: ActionReport {
                    decision: self.compute,
                    compute: self.compute,
                    ..ActionReport::of(step, robot as u32, primitive)
                },
                at,
            });
        }
        Ok(0)
    }

    fn stop(&mut self, _last_step: u64) -> Result<(), ServeError> {
        Ok(())
    }
}

/// The record of `steps` steps of `episode` played by a [`GreedyTeam`], as `world-sim
/// serve` writes it.
pub fn greedy_record(
    episode: &mut super::Episode,
    steps: u64,
) -> Result<Vec<episode::StepRecord>, ServeError> {
    let mut lines = episode::recording::JsonLines(Vec::new());
    let mut team = GreedyTeam::new(episode.world().robot);
    let pace = super::Pace {
        deadline: Duration::from_secs(1),
        period: Duration::ZERO,
        first_deadline: Duration::from_secs(1),
    };
    super::run_episode(episode, steps, pace, &mut team, &mut [&mut lines])?;
    let text = String::from_utf8(lines.0).expect("the record is JSON");
    Ok(
        episode::recording::parse_json_lines(&text, "<greedy episode>")
            .expect("the record just written reads back"),
    )
}
