//! The codes by name: bimix itself and the three peers it is checked against. One enum for the CLI
//! (clap value lists), Python, the runners and every result row (serde spells them lowercase, as
//! the recorded files always have).

use crate::error::{BimixError, Result};
use serde::{Deserialize, Serialize};

/// A code whose results bimix reads. Declared in alphabetical order so that sorted lists (the
/// cross-check's tables, the race's rows) come out as they did when codes were strings.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "harness", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Code {
    #[default]
    Bimix,
    Lammps,
    Liggghts,
    Yade,
}

/// A peer code: one bimix exports scenes to and runs as an external process.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "harness", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Peer {
    Lammps,
    Liggghts,
    Yade,
}

impl Code {
    /// Every code, in declaration order.
    pub const ALL: [Code; 4] = [Code::Bimix, Code::Lammps, Code::Liggghts, Code::Yade];

    /// The name the CLI, the output folders and the result rows use.
    pub fn name(self) -> &'static str {
        match self {
            Code::Bimix => "bimix",
            Code::Lammps => "lammps",
            Code::Liggghts => "liggghts",
            Code::Yade => "yade",
        }
    }

    /// The peer this code is, if it is one.
    pub fn peer(self) -> Option<Peer> {
        match self {
            Code::Bimix => None,
            Code::Lammps => Some(Peer::Lammps),
            Code::Liggghts => Some(Peer::Liggghts),
            Code::Yade => Some(Peer::Yade),
        }
    }

    /// The peers in a list of codes (bimix always runs, so naming it adds nothing), each once.
    pub fn peers(codes: &[Code]) -> Vec<Peer> {
        let mut list: Vec<Peer> = vec![];
        for p in codes.iter().filter_map(|c| c.peer()) {
            if !list.contains(&p) {
                list.push(p);
            }
        }
        list
    }

    /// A code from its name, as Python passes it; an unknown name is an error naming `field`.
    pub fn parse(name: &str, field: &str) -> Result<Code> {
        Code::ALL.into_iter().find(|c| c.name() == name).ok_or_else(|| BimixError::invalid(field, name, "known codes: bimix, yade, liggghts, lammps"))
    }
}

impl Peer {
    /// Every peer, in declaration order.
    pub const ALL: [Peer; 3] = [Peer::Lammps, Peer::Liggghts, Peer::Yade];

    pub fn name(self) -> &'static str {
        self.code().name()
    }

    /// Why this peer has no direct shear driver, if it has none (the export and the driver
    /// lookup refuse it with this reason).
    pub fn no_shear_driver(self) -> Option<&'static str> {
        match self {
            // Friction brings in rotations, and bimix damps them (PFC's local damping); the
            // translational emulation (fix addforce) reaches the forces only.
            Peer::Liggghts => Some("LIGGGHTS 3.8.0 has no Python and no local damping of the rotations"),
            Peer::Lammps | Peer::Yade => None,
        }
    }

    pub fn code(self) -> Code {
        match self {
            Peer::Lammps => Code::Lammps,
            Peer::Liggghts => Code::Liggghts,
            Peer::Yade => Code::Yade,
        }
    }
}

impl std::fmt::Display for Code {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::fmt::Display for Peer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_through_serde_clap_and_parse() {
        for c in Code::ALL {
            assert_eq!(serde_json::to_string(&c).unwrap(), format!("\"{}\"", c.name()));
            assert_eq!(serde_json::from_str::<Code>(&format!("\"{c}\"")).unwrap(), c);
            assert_eq!(Code::parse(c.name(), "codes").unwrap(), c);
            #[cfg(feature = "harness")]
            assert_eq!(<Code as clap::ValueEnum>::from_str(c.name(), false).unwrap(), c);
            assert_eq!(c.peer().map(Peer::code).unwrap_or(Code::Bimix), c);
        }
        let e = Code::parse("lammmps", "codes").unwrap_err().to_string();
        assert!(e.contains("codes") && e.contains("lammmps") && e.contains("yade, liggghts, lammps"), "{e}");
        assert_eq!(Code::peers(&[Code::Yade, Code::Bimix, Code::Yade, Code::Liggghts]), vec![Peer::Yade, Peer::Liggghts]);
    }

    #[test]
    fn sorted_codes_keep_the_order_of_their_names() {
        let mut codes = [Code::Yade, Code::Bimix, Code::Lammps, Code::Liggghts];
        codes.sort();
        let names: Vec<&str> = codes.iter().map(|c| c.name()).collect();
        let mut sorted = names.clone();
        sorted.sort();
        assert_eq!(names, sorted);
    }
}
