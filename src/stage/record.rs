//! What a stage records, declared once: each record lists its columns (name, units, how to read
//! and write them) and every consumer — the HDF5 series of a state, resume, the scene's CSV
//! files, the studies — goes through that list.

pub use crate::checkpoint::Series;

/// One column of a record: its name and units, and how to take it out of (and put it back into)
/// the record. A scalar of the record is a column of one value.
pub struct Column<R> {
    /// Dataset name.
    pub name: &'static str,
    /// Units (`"1"` for dimensionless).
    pub units: &'static str,
    /// Its values in `r`.
    pub get: fn(&R) -> Vec<f64>,
    /// Sets it in `r` from stored values.
    pub set: fn(&mut R, &[f64]),
    /// One value per sample (a CSV column); false for scalars and per-staple lists.
    pub sampled: bool,
}

/// A column of a record's `Vec<f64>` field sampled with the record, of (`per_staple`) a list
/// that is not, or (`scalar`) of one value: `column!("time", "s", time)`,
/// `column!(per_staple "tension", "N", tension)`, `column!(scalar "packing_fraction", "1",
/// packing_fraction)`.
#[macro_export]
macro_rules! column {
    ($name:literal, $units:literal, $($field:ident).+) => {
        $crate::stage::record::Column {
            name: $name,
            units: $units,
            get: |r| r.$($field).+.clone(),
            set: |r, v| r.$($field).+ = v.to_vec(),
            sampled: true,
        }
    };
    (per_staple $name:literal, $units:literal, $($field:ident).+) => {
        $crate::stage::record::Column {
            name: $name,
            units: $units,
            get: |r| r.$($field).+.clone(),
            set: |r, v| r.$($field).+ = v.to_vec(),
            sampled: false,
        }
    };
    (scalar $name:literal, $units:literal, $($field:ident).+) => {
        $crate::stage::record::Column {
            name: $name,
            units: $units,
            get: |r| vec![r.$($field).+ as f64],
            set: |r, v| r.$($field).+ = v.first().copied().unwrap_or_default() as _,
            sampled: false,
        }
    };
}
pub use crate::column;

/// A stage's record: its series group and its columns.
pub trait Record: Default + 'static {
    /// Series group in a state file (the stage's name).
    const GROUP: &'static str;
    /// The columns, in the order they are stored.
    const COLUMNS: &'static [Column<Self>];

    /// Columns whose set depends on the run (the entanglement record), after the fixed ones.
    fn extra_columns(&self) -> Vec<(String, String, Vec<f64>)> {
        Vec::new()
    }

    /// Reads back what [`Record::extra_columns`] wrote.
    fn read_extra(&mut self, _series: &Series) {}

    /// The record as a series group.
    fn series(&self) -> Series {
        let mut columns: Vec<(String, String, Vec<f64>)> = Self::COLUMNS
            .iter()
            .map(|c| (c.name.to_string(), c.units.to_string(), (c.get)(self)))
            .collect();
        columns.extend(self.extra_columns());
        Series {
            group: Self::GROUP.into(),
            columns,
        }
    }

    /// The record from its series group (columns absent from an older file stay at their
    /// defaults).
    fn from_series(series: &Series) -> Self {
        let mut r = Self::default();
        for c in Self::COLUMNS {
            if let Some(v) = series.column(c.name) {
                (c.set)(&mut r, v);
            }
        }
        r.read_extra(series);
        r
    }

    /// The record's sampled columns as CSV text.
    fn csv(&self) -> String {
        let columns: Vec<(String, Vec<f64>)> = Self::COLUMNS
            .iter()
            .filter(|c| c.sampled)
            .map(|c| (csv_header(c.name, c.units), (c.get)(self)))
            .collect();
        csv_text(&columns)
    }

    /// The record from the series groups of a state, default if its group is absent.
    fn from_state(series: &[Series]) -> Self {
        series
            .iter()
            .find(|s| s.group == Self::GROUP)
            .map_or_else(Self::default, Self::from_series)
    }
}

/// A column's CSV header: `name_units`, the units' `/` written `_`, none for `"1"`
/// (`time_s`, `speed_m_s`, `extension_ratio`).
pub fn csv_header(name: &str, units: &str) -> String {
    if units == "1" || units.is_empty() {
        name.to_string()
    } else {
        format!("{name}_{}", units.replace('/', "_"))
    }
}

/// Rows of equally long columns as CSV text with a header line.
pub fn csv_text(columns: &[(String, Vec<f64>)]) -> String {
    let rows = columns.iter().map(|c| c.1.len()).min().unwrap_or(0);
    let mut s = columns
        .iter()
        .map(|c| c.0.as_str())
        .collect::<Vec<_>>()
        .join(",");
    s.push('\n');
    for i in 0..rows {
        let row: Vec<String> = columns.iter().map(|c| format!("{:.9e}", c.1[i])).collect();
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Default, PartialEq)]
    struct Toy {
        time: Vec<f64>,
        height: f64,
        steps: u64,
    }

    impl Record for Toy {
        const GROUP: &'static str = "toy";
        const COLUMNS: &'static [Column<Self>] = &[
            column!("time", "s", time),
            column!(scalar "height", "m", height),
            column!(scalar "steps", "1", steps),
        ];
    }

    #[test]
    fn a_record_round_trips_through_its_series() {
        let r = Toy {
            time: vec![0.0, 0.5, 1.0],
            height: 2.5e-3,
            steps: 42,
        };
        let s = r.series();
        assert_eq!(s.group, "toy");
        assert_eq!(s.column("height"), Some(&[2.5e-3][..]));
        assert_eq!(Toy::from_series(&s), r);
        let text = r.csv();
        assert_eq!(text.lines().next(), Some("time_s"));
        assert_eq!(text.lines().count(), 4);
    }
}
