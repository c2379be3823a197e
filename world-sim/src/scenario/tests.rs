//! Scenarios read, resolved and refused.

use super::*;

#[test]
fn expected_detections_follow_density_not_team_size() {
    let paper = Scenario::resolve("paper").unwrap();
    for robots in [16, 256] {
        let e = paper.expected_detections(robots);
        // 1 robot per 500 cells within a disc of the proximity range, 42; 2/99 of the
        // 1,209 cells of the plus of arms 26 and width 13.
        assert!((e.robots - 11.1).abs() < 0.7, "{robots}: {e:?}");
        assert!(
            (e.targets - 1209.0 * 2.0 / 99.0).abs() < 0.01,
            "{robots}: {e:?}"
        );
    }
}

#[test]
fn presets_parse() {
    for (name, _) in PRESETS {
        let s = Scenario::resolve(name).unwrap();
        assert_eq!(s.name, name);
    }
}

#[test]
fn paper_map_sides_follow_the_public_code() {
    let s = Scenario::resolve("paper").unwrap();
    for (n, side) in [
        (4, 44),
        (6, 54),
        (8, 63),
        (10, 70),
        (20, 100),
        (30, 122),
        (40, 141),
        (50, 158),
        (100, 223),
    ] {
        assert_eq!(s.grid(n), Grid::new(side, side), "N = {n}");
    }
}

#[test]
fn unknown_key_names_file_and_key() {
    let text = PRESETS[0].1.replace("speed = 1", "speed = 1\nsped = 2");
    let err = Scenario::parse(&text, "my.toml").unwrap_err().to_string();
    assert!(err.contains("my.toml") && err.contains("sped"), "{err}");
}

#[test]
fn a_proximity_range_too_short_for_the_separation_rule_is_refused() {
    let robots = "communication_range = 10.0";
    let short = PRESETS[0]
        .1
        .replace(robots, &format!("{robots}\nproximity_range = 30.0"));
    let err = Scenario::parse(&short, "my.toml").unwrap_err().to_string();
    assert!(
        err.contains("robots.proximity_range") && err.contains("42"),
        "{err}"
    );
    let off = format!("{short}\n[safety]\nmin_separation = 0\n");
    assert!(Scenario::parse(&off, "my.toml").is_ok());
    let never = format!("{}\n[safety]\nlost_link_steps = 0\n", PRESETS[0].1);
    let err = Scenario::parse(&never, "my.toml").unwrap_err().to_string();
    assert!(err.contains("safety.lost_link_steps"), "{err}");
}

#[test]
fn out_of_range_value_names_the_key() {
    let text = PRESETS[0]
        .1
        .replace("density = 0.020202020202020204", "density = 1.5");
    let err = Scenario::parse(&text, "my.toml").unwrap_err().to_string();
    assert!(
        err.contains("my.toml") && err.contains("targets.density"),
        "{err}"
    );
}

#[test]
fn a_features_table_is_refused_with_the_reason() {
    let text = format!("{}\n[features]\nnearest_robots = 10\n", PRESETS[0].1);
    let err = Scenario::parse(&text, "old.toml").unwrap_err().to_string();
    assert!(
        err.contains("old.toml") && err.contains("feature set"),
        "{err}"
    );
}

#[test]
fn unknown_name_is_an_error() {
    assert!(matches!(
        Scenario::resolve("nope"),
        Err(ScenarioError::Unknown(_))
    ));
}
