//! The runtime as real processes: `world-sim serve` and N `robot-node`s over iceoryx2, each
//! its own process (hosted by the launcher's binary, which runs the same library entry points
//! as the `world-sim` and `robot-node` binaries).
//!
//! Checks the design's invariant (the gnn processes choose exactly what one batched forward
//! of the same bundle chooses on every recorded state, logits within 1e-4), that decent in
//! processes chooses exactly the planner's decent, that pushed weights switch the whole team
//! at one step and a bad bundle is rejected by every robot, and that no process and no
//! iceoryx2 file outlives a run, a clean one or one where a robot was killed with SIGKILL.

use crate::common;

use common::{
    Setup, Team, assert_gnn_matches_batched, assert_no_files, check_against_planner, run_name,
};
use models::signing::TeamKey;
use std::process::Command;
use std::time::Duration;
use wire::cleanup_run;

#[test]
fn gnn_in_processes_equals_the_batched_forward() {
    for (robots, seed) in [(8, 12), (8, 3), (20, 7)] {
        assert_gnn_matches_batched(&format!("gnn{robots}-{seed}"), robots, 1, 30, seed);
    }
}
#[test]
fn decent_in_processes_equals_the_planner_and_leaves_nothing() {
    let run = run_name("decent");
    let (robots, steps, seed) = (8, 40, 11);
    let mut team = Team::start(&run, &Setup::decent(robots, steps, seed, 5_000));
    team.wait(Duration::from_secs(120));
    assert!(team.sim.wait().unwrap().success());
    for r in &mut team.robots {
        assert!(r.wait().unwrap().success());
    }
    let lines = team.lines();
    assert_eq!(lines.len(), steps as usize);
    let linked = check_against_planner(&lines, robots as usize, seed);
    assert!(linked > 0, "some steps must exercise communication");
    // Every process exited by itself; none was cleaned up after: a clean run leaves nothing.
    assert_no_files(&run);
}

#[test]
fn a_robot_killed_with_sigkill_is_missing_and_its_files_are_cleaned() {
    let run = run_name("sigkill");
    let (robots, steps, seed) = (4, 30, 5);
    // Paced, so that the kill lands mid-episode rather than after the last step.
    let setup = Setup {
        period_ms: 20,
        ..Setup::decent(robots, steps, seed, 300)
    };
    let mut team = Team::start(&run, &setup);
    team.wait_for_steps(5);
    team.robots[2].kill().unwrap();
    team.robots[2].wait().unwrap();
    team.wait(Duration::from_secs(120));
    let lines = team.lines();
    assert_eq!(lines.len(), steps as usize);
    assert!(lines.last().unwrap().missing.contains(&2));
    assert!(lines.iter().all(|l| l.missing.iter().all(|&m| m == 2)));
    // Every process of the team has exited (`team.wait`), none was cleaned up after: the
    // last of them to exit removed the killed robot's files as it tidied the domain.
    assert_no_files(&run);
    let _ = cleanup_run(&run);
}

#[test]
fn tidying_a_host_domain_removes_its_files_only_once_its_last_node_is_gone() {
    let run = run_name("tidy");
    let (host_0, host_1) = (run.on_host(0), run.on_host(1));
    let keeper = host_0.node("keeper").unwrap();
    let node = host_1.node("robot-1").unwrap();
    let files_of = |prefix: &str| {
        wire::leftover_files(&run)
            .unwrap()
            .into_iter()
            .filter(|p| p.file_name().unwrap().to_str().unwrap().starts_with(prefix))
            .count()
    };
    assert!(
        wire::tidy_domain(&host_1).unwrap().is_empty(),
        "robot-1 is alive"
    );
    drop(node);
    assert!(!wire::tidy_domain(&host_1).unwrap().is_empty());
    assert_eq!(files_of(&host_1.host_file_prefix()), 0);
    assert!(
        files_of(&host_0.host_file_prefix()) > 0,
        "host 0 is untouched"
    );
    assert!(
        wire::tidy_domain(&host_0).unwrap().is_empty(),
        "keeper is alive"
    );
    drop(keeper);
    wire::tidy_domain(&host_0).unwrap();
    assert_no_files(&run);
}

#[test]
fn cleanup_refuses_a_live_run_and_ignores_other_runs() {
    let run = run_name("live");
    let other = run_name("other");
    let node = run.node("holder").unwrap();
    assert!(cleanup_run(&run).is_err());
    assert!(cleanup_run(&other).unwrap().files.is_empty());
    drop(node);
    cleanup_run(&run).unwrap();
    assert_no_files(&run);
}

#[test]
fn pushed_weights_switch_the_whole_team_at_one_step_and_bad_ones_are_rejected() {
    let mut tampered = models::DEFAULT_BUNDLE.to_vec();
    let middle = tampered.len() / 2;
    tampered[middle] ^= 0x55;
    push_to_a_team("push", 1, None, &[(tampered, None)]);
}

#[test]
fn a_team_with_a_key_takes_only_bundles_signed_with_it_over_two_hosts() {
    let dir = tempfile::tempdir().unwrap();
    let (secret, public) = (dir.path().join("team.key"), dir.path().join("team.pub"));
    let key = TeamKey::generate().unwrap();
    key.save(&secret, &public).unwrap();
    let intruder = TeamKey::from_secret([3; 32]);
    let rejected = [
        (common::other_bundle(), None),
        (common::other_bundle(), Some(&intruder)),
    ];
    push_to_a_team("push-signed", 2, Some((&public, &key)), &rejected);
}

/// Pushes each of `rejected` (a bundle and the key it is signed with), which every robot
/// must reject, then a valid bundle (signed with the team's key if it has one), which the
/// whole team switches to at one step, into a gnn team of 8 over `hosts` hosts; checks the
/// record.
fn push_to_a_team(
    test: &str,
    hosts: u32,
    team_key: Option<(&std::path::Path, &TeamKey)>,
    rejected: &[(Vec<u8>, Option<&TeamKey>)],
) {
    let run = run_name(test);
    let public = team_key.map(|(path, _)| path.display().to_string());
    let mut policy = vec!["--policy", "gnn"];
    if let Some(public) = &public {
        policy.extend(["--team-key", public.as_str()]);
    }
    let setup = Setup {
        robots: 8,
        steps: 250,
        seed: 3,
        deadline_ms: 5_000,
        period_ms: 20,
        policy: &policy,
        decisions: false,
        hosts,
        wake_limit: 0,
        scenario: "paper",
    };
    let mut team = Team::start(&run, &setup);
    team.wait_for_steps(10);
    let network = team.network_session();
    let push = |bundle: &[u8], version: u32, key: Option<&TeamKey>| {
        coordinator::push::push(&coordinator::push::Push {
            run: &run,
            bundle,
            version: Some(version),
            key,
            switch_at: None,
            timeout: Duration::from_secs(30),
            network: network.as_ref(),
        })
        .unwrap()
    };
    let mut version = 1;
    for (bundle, key) in rejected {
        version += 1;
        let outcome = push(bundle, version, *key);
        let coordinator::push::PushOutcome::Rejected { robots, .. } = outcome else {
            panic!("version {version} was accepted: {outcome:?}");
        };
        assert!(!robots.is_empty(), "robots reject version {version}");
    }
    let good = version + 1;
    let outcome = push(&common::other_bundle(), good, team_key.map(|(_, key)| key));
    let coordinator::push::PushOutcome::Switched { version, step } = outcome else {
        panic!("a valid bundle was not taken: {outcome:?}");
    };
    assert_eq!(version, good);
    team.wait(Duration::from_secs(120));
    let lines = team.lines();
    assert_eq!(lines.len(), setup.steps as usize);
    let switch = lines
        .iter()
        .find(|l| l.weights_version == good)
        .expect("the record shows the switch")
        .step;
    assert!(
        switch <= step,
        "record switch {switch}, coordinator saw {step}"
    );
    for line in &lines {
        assert!(
            line.missing.is_empty(),
            "step {}: {:?}",
            line.step,
            line.missing
        );
        let want = if line.step < switch { 1 } else { good };
        assert_eq!(line.weights_version == good, line.step >= switch);
        for r in &line.robots {
            assert_eq!(r.weights_version, want, "step {} robot {}", line.step, r.id);
        }
    }
    for bad in 2..good {
        assert!(
            lines
                .iter()
                .any(|l| l.robots.iter().any(|r| r.rejected_version == bad)),
            "the record shows the rejection of version {bad}"
        );
    }
    // Every process of the team has exited (`team.wait`): it leaves nothing by itself.
    assert_no_files(&run);
    let _ = cleanup_run(&run);
}

#[test]
fn a_second_serve_of_a_served_run_is_refused_and_leaves_its_record_alone() {
    let run = run_name("served-twice");
    let record = std::env::temp_dir().join(format!("{run}.jsonl"));
    let serve = || {
        let mut command = Command::new(common::HOST);
        command
            .args([
                "__world-sim",
                "--run",
                run.as_str(),
                "--robots",
                "2",
                "--steps",
                "5",
            ])
            .args(["--startup-timeout-ms", "60000", "--record"])
            .arg(&record);
        command
    };
    let mut first = serve().spawn().unwrap();
    let start = std::time::Instant::now();
    // Up once its node is live and it has created its record (after its team's ports).
    while !(record.exists()
        && wire::live_nodes(&run)
            .unwrap_or_default()
            .iter()
            .any(|n| n == wire::SIM_NODE))
    {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "the first world-sim never came up"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::fs::write(&record, "a line the first world-sim owns\n").unwrap();
    let second = serve().output().unwrap();
    let _ = first.kill();
    let _ = first.wait();
    assert_eq!(second.status.code(), Some(2), "{second:?}");
    assert!(String::from_utf8_lossy(&second.stderr).contains("already has a live world-sim"));
    let kept = std::fs::read_to_string(&record).unwrap();
    let _ = std::fs::remove_file(&record);
    assert_eq!(
        kept, "a line the first world-sim owns\n",
        "the record was not touched"
    );
    cleanup_run(&run).unwrap();
    assert_no_files(&run);
}

/// world-sim's wake gate seen from the robots' own clocks: with `--wake-limit 1` the next
/// group (connected component) is woken only once the woken robots have all decided, so in
/// most steps robots of different groups do not decide at the same time; woken all at once,
/// they do in every step. Not in every step behind the gate: it holds back wake-ups, not
/// observations, which world-sim publishes to every robot at once, so a robot still busy
/// after its last decision (here, writing its decision log) finds its next observation
/// without being woken (8 of 40 steps on an idle machine); and a gate whose woken robots are
/// all silent for 20 ms wakes the rest.
#[test]
fn the_wake_gate_keeps_robots_of_different_groups_from_deciding_at_once() {
    let (gated, gated_steps) = steps_deciding_across_groups("gate-on", 1);
    let (open, open_steps) = steps_deciding_across_groups("gate-off", 0);
    eprintln!(
        "steps with two groups deciding at once: {gated} of {gated_steps} behind the gate, \
         {open} of {open_steps} without it"
    );
    assert!(
        open * 4 >= open_steps * 3,
        "woken at once, robots of different groups decide together in most steps: \
         {open} of {open_steps}"
    );
    assert!(
        gated * 2 <= gated_steps,
        "behind a wake limit of 1, groups decide one after the other: \
         {gated} of {gated_steps} steps had two groups deciding at once"
    );
}

/// Runs a decent team of 10 behind a wake gate of `wake_limit` (0: none) and returns how many
/// of its steps with more than one group had robots of two groups deciding at once, by the
/// robots' own timestamps, and how many such steps there were.
fn steps_deciding_across_groups(test: &str, wake_limit: u32) -> (usize, usize) {
    let run = run_name(test);
    let (robots, steps, seed) = (10, 40, 1);
    let setup = Setup {
        decisions: true,
        wake_limit,
        ..Setup::decent(robots, steps, seed, 5_000)
    };
    let mut team = Team::start(&run, &setup);
    team.wait(Duration::from_secs(120));
    let lines = team.lines();
    assert_eq!(lines.len(), steps as usize);
    let decisions: Vec<Vec<serde_json::Value>> =
        (0..robots as usize).map(|i| team.decisions(i)).collect();
    let (mut crossing, mut counted) = (0, 0);
    for line in &lines {
        let world = line.world.as_ref().expect("the record carries the world");
        let mut group_of = vec![0; robots as usize];
        let groups = world.graph().components();
        if groups.len() < 2 {
            continue;
        }
        for (g, members) in groups.iter().enumerate() {
            for &robot in members {
                group_of[robot as usize] = g;
            }
        }
        let spans: Vec<(u64, u64, usize)> = decisions
            .iter()
            .enumerate()
            .map(|(robot, log)| {
                let d = log
                    .iter()
                    .find(|d| d["step"] == line.step)
                    .unwrap_or_else(|| panic!("robot {robot} logged step {}", line.step));
                let at = |key: &str| d[key].as_u64().expect("a timestamp");
                (
                    at("received_unix_ns"),
                    at("decided_unix_ns"),
                    group_of[robot],
                )
            })
            .collect();
        counted += 1;
        let together = spans
            .iter()
            .any(|a| spans.iter().any(|b| a.2 != b.2 && a.0 < b.1 && b.0 < a.1));
        crossing += usize::from(together);
    }
    assert!(counted * 2 >= lines.len(), "most steps have several groups");
    (crossing, counted)
}
