//! The measured quantities of a case as a type (never a column name parsed back): what the
//! cross-check, the equivalence studies and the gate compare, with their names in files, their
//! labels and their margins in one place. An unknown name does not parse; a new quantity does not
//! compile until every comparison says what it is.

use serde::{Deserialize, Serialize};

/// The cross-code margins (issue 4's aims): a difference of porosity, ZL or Z inside them is
/// "the same packing" for every equivalence verdict in bimix.
pub const POROSITY_MARGIN: f64 = 0.005;
pub const ZL_MARGIN: f64 = 0.1;
pub const Z_MARGIN: f64 = 0.1;
/// The margin of a peak friction angle, deg: the shear gate's floor, a tenth of the spread
/// between Table 2's friction cases at one P.
pub const PHI_MARGIN_DEG: f64 = 1.0;

/// One measured quantity of a case.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(into = "String", try_from = "String")]
pub enum Quantity {
    /// Porosity in the measurement circle (or sphere).
    Porosity,
    /// Partial coordination number of the large particles, 2 C_LL / N_L.
    Zl,
    /// Mechanical coordination number of the sample.
    Z,
    /// Peak friction angle of the direct shear test with Table 2's case, deg.
    PhiMax(u32),
}

impl Quantity {
    /// The packing quantities every preparation gates.
    pub const PACKING: [Quantity; 3] = [Quantity::Porosity, Quantity::Zl, Quantity::Z];

    /// The name in runs.csv and gate.csv.
    pub fn name(self) -> String {
        match self {
            Quantity::Porosity => "porosity".into(),
            Quantity::Zl => "zl".into(),
            Quantity::Z => "z".into(),
            Quantity::PhiMax(c) => format!("phi_max_case{c}"),
        }
    }

    /// The name a reader sees.
    pub fn label(self) -> String {
        match self {
            Quantity::Porosity => "porosity".into(),
            Quantity::Zl => "ZL".into(),
            Quantity::Z => "Z".into(),
            Quantity::PhiMax(c) => format!("phi_max case {c} (deg)"),
        }
    }

    /// The cross-code margin of the quantity (the equivalence interval is read against it).
    pub fn margin(self) -> f64 {
        match self {
            Quantity::Porosity => POROSITY_MARGIN,
            Quantity::Zl => ZL_MARGIN,
            Quantity::Z => Z_MARGIN,
            Quantity::PhiMax(_) => PHI_MARGIN_DEG,
        }
    }
}

/// A record that holds the packing quantities (a summary, a cross-check row, a study's run).
pub trait Packing {
    fn porosity(&self) -> f64;
    fn zl(&self) -> f64;
    fn z(&self) -> f64;

    /// The value of `q` (`None` for a quantity a packing does not hold: a shear angle).
    fn value(&self, q: Quantity) -> Option<f64> {
        match q {
            Quantity::Porosity => Some(self.porosity()),
            Quantity::Zl => Some(self.zl()),
            Quantity::Z => Some(self.z()),
            Quantity::PhiMax(_) => None,
        }
    }
}

/// `impl Packing for T` from T's fields `porosity`, `zl`, `z`.
#[macro_export]
macro_rules! packing_fields {
    ($t:ty) => {
        impl $crate::quantity::Packing for $t {
            fn porosity(&self) -> f64 {
                self.porosity
            }
            fn zl(&self) -> f64 {
                self.zl
            }
            fn z(&self) -> f64 {
                self.z
            }
        }
    };
}

impl std::fmt::Display for Quantity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

impl From<Quantity> for String {
    fn from(q: Quantity) -> String {
        q.name()
    }
}

impl TryFrom<String> for Quantity {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        match s.as_str() {
            "porosity" => Ok(Quantity::Porosity),
            "zl" => Ok(Quantity::Zl),
            "z" => Ok(Quantity::Z),
            _ => s
                .strip_prefix("phi_max_case")
                .and_then(|c| c.parse::<u32>().ok())
                .filter(|c| (1..=4).contains(c))
                .map(Quantity::PhiMax)
                .ok_or_else(|| format!("`{s}` is not a gated quantity (porosity, zl, z, phi_max_case1..4)")),
        }
    }
}

/// The friction-angle difference at which Table 5 reads the onset of a threshold, deg.
pub const ONSET_DEG: f64 = 1.0;

/// The partial coordination levels the paper reads its thresholds at: (PL, PS) = (2, 1) in 2D
/// (Table 6's PLm and PSm), (3, 1.5) in 3D (Table 7).
pub fn zl_levels(dim: u32) -> (f64, f64) {
    if dim == 2 {
        (2.0, 1.0)
    } else {
        (3.0, 1.5)
    }
}

/// Which threshold: the large particles' skeleton (PL) or the small ones' (PS).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    Large,
    Small,
}

impl Side {
    /// "PL" or "PS".
    pub fn name(self) -> &'static str {
        match self {
            Side::Large => "PL",
            Side::Small => "PS",
        }
    }
}

/// A number of the paper's Tables 4-7 as bimix reads it from its cases: what a table row, a
/// verdict and a box-convergence row are about. Written to files as its label and read back
/// from it; nothing downstream takes a label apart.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(into = "String", try_from = "String")]
pub enum Reading {
    /// P where the mean ZL(P) curve crosses the `side`'s level of `dim` ([`zl_levels`]): Table 6's
    /// PLm and PSm, Table 7's PL and PS.
    ZlCrossing { side: Side, dim: u32 },
    /// P of the porosity minimum: Table 6's PLm by the paper's Eq. 4.
    MinPorosity,
    /// The paper's fits of Table 7: Eq. 5 (PL) and Eq. 6 (PS).
    Fit(Side),
    /// Table 5's range as a table row: its midpoint.
    RangeMidpoint(Side),
    /// Table 5's range as judged: the two sheared P that bracket the onset ([`ONSET_DEG`]).
    Range(Side),
    /// Table 4: the peak friction angle of Table 2's case at P.
    PhiMax { case: u32, p_percent: f64 },
}

impl Reading {
    /// The ZL level a crossing is read at (None for the other readings).
    pub fn zl_level(self) -> Option<f64> {
        match self {
            Reading::ZlCrossing { side, dim } => {
                let (l, s) = zl_levels(dim);
                Some(if side == Side::Large { l } else { s })
            }
            _ => None,
        }
    }

    /// The threshold a reading estimates, if it is one (not a friction angle).
    pub fn side(self) -> Option<Side> {
        match self {
            Reading::ZlCrossing { side, .. } | Reading::Fit(side) | Reading::RangeMidpoint(side) | Reading::Range(side) => Some(side),
            Reading::MinPorosity => Some(Side::Large),
            Reading::PhiMax { .. } => None,
        }
    }

    /// The threshold's name as the paper writes it ("PLm", "PS", ...), and how it is read.
    pub fn parts(self) -> (String, String) {
        match self {
            Reading::ZlCrossing { side, dim } => {
                let name = if dim == 2 { format!("{}m", side.name()) } else { side.name().to_string() };
                (name, format!("P at ZL = {}", self.zl_level().unwrap_or(f64::NAN)))
            }
            Reading::MinPorosity => ("PLm".into(), "P at min porosity (paper: Eq. 4)".into()),
            Reading::Fit(side) => (side.name().into(), if side == Side::Large { "Eq. 5".into() } else { "Eq. 6".into() }),
            Reading::RangeMidpoint(side) => (format!("{} range midpoint", side.name()), String::new()),
            Reading::Range(side) => (format!("{} range (dphi onset at {ONSET_DEG} deg)", side.name()), String::new()),
            Reading::PhiMax { case, p_percent } => (format!("phi_max case {case} P {p_percent}"), String::new()),
        }
    }

    /// The label in tables and files: "PLm: P at ZL = 2", "PL: Eq. 5", "PS range midpoint", ...
    pub fn label(self) -> String {
        match self.parts() {
            (name, how) if how.is_empty() => name,
            (name, how) => format!("{name}: {how}"),
        }
    }

    /// Every threshold reading of Tables 5-7 (the labels a file may hold, besides Table 4's angles).
    pub fn thresholds() -> Vec<Reading> {
        let mut all = vec![];
        for side in [Side::Large, Side::Small] {
            all.extend([Reading::ZlCrossing { side, dim: 2 }, Reading::ZlCrossing { side, dim: 3 }, Reading::Fit(side), Reading::RangeMidpoint(side), Reading::Range(side)]);
        }
        all.push(Reading::MinPorosity);
        all
    }
}

impl std::fmt::Display for Reading {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.label())
    }
}

impl From<Reading> for String {
    fn from(r: Reading) -> String {
        r.label()
    }
}

impl TryFrom<String> for Reading {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        Reading::try_from(s.as_str())
    }
}

impl TryFrom<&str> for Reading {
    type Error = String;
    fn try_from(s: &str) -> Result<Self, String> {
        if let Some(r) = Reading::thresholds().into_iter().find(|r| r.label() == s) {
            return Ok(r);
        }
        // "phi_max case C P p"
        let angle = s.strip_prefix("phi_max case ").and_then(|t| t.split_once(" P ")).and_then(|(c, p)| Some(Reading::PhiMax { case: c.parse().ok()?, p_percent: p.parse().ok()? }));
        angle.filter(|r| r.label() == s).ok_or_else(|| format!("`{s}` is not a reading of Tables 4-7"))
    }
}

/// One of the paper's tables that bimix regenerates: 4 and 5 (2D direct shear: peak angles and
/// their threshold ranges), 6 (2D thresholds) and 7 (3D thresholds). Written to files, printed and
/// given on the command line as its number.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(into = "u32", try_from = "u32")]
pub enum Table {
    Four,
    Five,
    Six,
    Seven,
}

impl Table {
    pub const ALL: [Table; 4] = [Table::Four, Table::Five, Table::Six, Table::Seven];

    pub fn number(self) -> u32 {
        match self {
            Table::Four => 4,
            Table::Five => 5,
            Table::Six => 6,
            Table::Seven => 7,
        }
    }

    /// The dimension of its cases: Table 7 is the 3D one.
    pub fn dim(self) -> u32 {
        if self == Table::Seven {
            3
        } else {
            2
        }
    }

    /// The thresholds table of a dimension (6 for 2D, 7 for 3D).
    pub fn thresholds_of(dim: u32) -> Table {
        if dim == 3 {
            Table::Seven
        } else {
            Table::Six
        }
    }

    /// Tables 4 and 5 come from direct shear tests (of Table 6's 2D assemblies).
    pub fn is_shear(self) -> bool {
        matches!(self, Table::Four | Table::Five)
    }
}

impl std::fmt::Display for Table {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.number())
    }
}

impl From<Table> for u32 {
    fn from(t: Table) -> u32 {
        t.number()
    }
}

impl TryFrom<u32> for Table {
    type Error = String;
    fn try_from(n: u32) -> Result<Self, String> {
        Table::ALL.into_iter().find(|t| t.number() == n).ok_or_else(|| format!("{n} is not a table bimix regenerates: 4, 5, 6 or 7"))
    }
}

impl std::str::FromStr for Table {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        s.trim().parse::<u32>().map_err(|_| format!("`{s}` is not a table number: 4, 5, 6 or 7")).and_then(Table::try_from)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_go_by_their_numbers() {
        for t in Table::ALL {
            assert_eq!(Table::try_from(t.number()).unwrap(), t);
            assert_eq!(t.to_string().parse::<Table>().unwrap(), t);
            assert_eq!(serde_json::to_string(&t).unwrap(), t.number().to_string());
        }
        assert_eq!((Table::Six.dim(), Table::Seven.dim(), Table::Four.dim()), (2, 3, 2));
        assert_eq!((Table::thresholds_of(2), Table::thresholds_of(3)), (Table::Six, Table::Seven));
        assert!("8".parse::<Table>().unwrap_err().contains("4, 5, 6 or 7"));
        assert!(serde_json::from_str::<Table>("3").is_err());
    }

    #[test]
    fn readings_keep_the_tables_labels_and_round_trip() {
        let crossing = |side, dim| Reading::ZlCrossing { side, dim };
        assert_eq!(crossing(Side::Large, 2).label(), "PLm: P at ZL = 2");
        assert_eq!(crossing(Side::Small, 2).label(), "PSm: P at ZL = 1");
        assert_eq!(crossing(Side::Large, 3).label(), "PL: P at ZL = 3");
        assert_eq!(crossing(Side::Small, 3).label(), "PS: P at ZL = 1.5");
        assert_eq!(Reading::MinPorosity.label(), "PLm: P at min porosity (paper: Eq. 4)");
        assert_eq!(Reading::Fit(Side::Small).label(), "PS: Eq. 6");
        assert_eq!(Reading::Range(Side::Large).label(), "PL range (dphi onset at 1 deg)");
        let angle = Reading::PhiMax { case: 3, p_percent: 70.0 };
        assert_eq!(angle.label(), "phi_max case 3 P 70");
        let mut all = Reading::thresholds();
        all.push(angle);
        for r in all {
            assert_eq!(Reading::try_from(r.label().as_str()), Ok(r));
        }
        assert!(Reading::try_from("PLm: P at ZL = 2.5").is_err());
        assert!(Reading::try_from("phi_max case 3 P 70 ").is_err());
        assert_eq!(crossing(Side::Small, 3).zl_level(), Some(1.5));
        assert_eq!(Reading::Fit(Side::Large).zl_level(), None);
    }

    #[test]
    fn names_round_trip_and_unknown_names_are_refused() {
        for q in [Quantity::Porosity, Quantity::Zl, Quantity::Z, Quantity::PhiMax(2), Quantity::PhiMax(4)] {
            assert_eq!(Quantity::try_from(q.name()), Ok(q));
        }
        assert!(Quantity::try_from("phi_max_case5".to_string()).unwrap_err().contains("phi_max_case5"));
        assert!(Quantity::try_from("ZL".to_string()).is_err(), "names are the file's, lower case");
        assert_eq!(Quantity::Zl.margin(), 0.1);
        assert_eq!(Quantity::Porosity.margin(), 0.005);
    }
}
