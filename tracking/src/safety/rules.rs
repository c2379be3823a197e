//! The rules by name, and sets of them: what a robot applies (`--safety`), and what acted on
//! one step's choice (an action report's `safety`).

use serde::{Deserialize, Serialize};
use std::fmt;

/// One rule of the safety layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Rule {
    Geofence,
    Separation,
    Stale,
    LostLinks,
    Deadline,
}

impl Rule {
    /// Every rule, in the order the layer applies them to a step (lost links act before the
    /// decision, in the exchange).
    pub const ALL: [Rule; 5] = [
        Rule::Stale,
        Rule::Deadline,
        Rule::LostLinks,
        Rule::Geofence,
        Rule::Separation,
    ];

    /// Its name on command lines, in files and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Rule::Geofence => "geofence",
            Rule::Separation => "separation",
            Rule::Stale => "stale",
            Rule::LostLinks => "lost-links",
            Rule::Deadline => "deadline",
        }
    }

    fn bit(self) -> u8 {
        1 << match self {
            Rule::Geofence => 0,
            Rule::Separation => 1,
            Rule::Stale => 2,
            Rule::LostLinks => 3,
            Rule::Deadline => 4,
        }
    }
}

impl fmt::Display for Rule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A set of rules: those a robot applies, or those that acted on one step's choice (the
/// action report carries it as [`Rules::bits`]).
#[derive(Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct Rules(u8);

impl Rules {
    pub const NONE: Rules = Rules(0);
    pub const ALL: Rules = Rules(0b1_1111);

    pub fn contains(self, rule: Rule) -> bool {
        self.0 & rule.bit() != 0
    }

    pub fn insert(&mut self, rule: Rule) {
        self.0 |= rule.bit();
    }

    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// Its bits, one per rule.
    pub fn bits(self) -> u8 {
        self.0
    }

    /// The set of `bits`; `None` if a bit names no rule.
    pub fn from_bits(bits: u8) -> Option<Rules> {
        (bits & !Rules::ALL.0 == 0).then_some(Rules(bits))
    }

    /// Its rules, in [`Rule::ALL`] order.
    pub fn iter(self) -> impl Iterator<Item = Rule> {
        Rule::ALL.into_iter().filter(move |&r| self.contains(r))
    }

    /// The rules of [`Rules::ALL`] not in this set.
    pub fn missing(self) -> Rules {
        Rules(Rules::ALL.0 & !self.0)
    }
}

impl std::ops::BitOr for Rules {
    type Output = Rules;

    fn bitor(self, other: Rules) -> Rules {
        Rules(self.0 | other.0)
    }
}

impl FromIterator<Rule> for Rules {
    fn from_iter<I: IntoIterator<Item = Rule>>(rules: I) -> Rules {
        let mut set = Rules::NONE;
        rules.into_iter().for_each(|r| set.insert(r));
        set
    }
}

impl fmt::Debug for Rules {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Rules({self})")
    }
}

/// `none`, `all`, or the rules' names joined by commas.
impl fmt::Display for Rules {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Rules::NONE => f.write_str("none"),
            Rules::ALL => f.write_str("all"),
            set => {
                let names: Vec<&str> = set.iter().map(Rule::name).collect();
                f.write_str(&names.join(","))
            }
        }
    }
}

/// A `--safety` value that names no rule set.
#[derive(Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "`{0}` is not a set of safety rules: on (all), off (none), or a comma-separated list of \
     geofence, separation, stale, lost-links, deadline"
)]
pub struct UnknownRules(pub String);

/// Parses `on`/`all`, `off`/`none`, or a comma-separated list of rule names.
impl std::str::FromStr for Rules {
    type Err = UnknownRules;

    fn from_str(text: &str) -> Result<Rules, UnknownRules> {
        match text.trim() {
            "on" | "all" => return Ok(Rules::ALL),
            "off" | "none" => return Ok(Rules::NONE),
            _ => {}
        }
        text.split(',')
            .map(|name| {
                Rule::ALL
                    .into_iter()
                    .find(|r| r.name() == name.trim())
                    .ok_or_else(|| UnknownRules(text.to_owned()))
            })
            .collect()
    }
}

/// As its text: a launch file's `safety = "geofence,separation"`, a report's rules.
impl Serialize for Rules {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Rules {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Rules, D::Error> {
        let text = String::deserialize(d)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rule_sets_parse_and_print() {
        assert_eq!("on".parse::<Rules>(), Ok(Rules::ALL));
        assert_eq!("off".parse::<Rules>(), Ok(Rules::NONE));
        let set: Rules = "separation, lost-links".parse().unwrap();
        assert!(set.contains(Rule::Separation) && set.contains(Rule::LostLinks));
        assert!(!set.contains(Rule::Geofence));
        assert_eq!(set.to_string(), "lost-links,separation");
        assert_eq!(set.to_string().parse::<Rules>(), Ok(set));
        assert_eq!(set.missing().to_string(), "stale,deadline,geofence");
        assert!("geofence,wind".parse::<Rules>().is_err());
        assert_eq!(Rules::from_bits(set.bits()), Some(set));
        assert_eq!(Rules::from_bits(0x80), None);
    }
}
