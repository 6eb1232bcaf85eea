//! The warning reporter: readers note what they skipped and carry on (DESIGN §10).

use std::collections::BTreeMap;
use std::fmt;

/// How many examples of each kind of problem are kept.
const EXAMPLES: usize = 3;

/// What a reader skipped or repaired, by kind, with the first few examples.
///
/// Skipping data counts as data loss ([`Report::lost_data`]); the CLI exits with code 3 then.
/// Frames that the source itself marks as failed (OpenFace `success = 0`) are not loss: they are
/// kept as "no pose" frames and counted separately.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Report {
    /// Skipped records by kind: count and the first examples.
    pub skipped: BTreeMap<String, Skipped>,
    /// Notes that are not data loss (for example "3 quaternions renormalised").
    pub notes: BTreeMap<String, u64>,
}

/// A kind of skipped record.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Skipped {
    /// How many.
    pub count: u64,
    /// The first few, with their place.
    pub examples: Vec<String>,
}

impl Report {
    /// Records one skipped record of `kind`, with an example message.
    pub fn skip(&mut self, kind: &str, example: impl FnOnce() -> String) {
        let entry = self.skipped.entry(kind.to_owned()).or_default();
        entry.count += 1;
        if entry.examples.len() < EXAMPLES {
            entry.examples.push(example());
        }
        log::debug!("skipped {kind}");
    }

    /// Records `n` skipped records of `kind` at once (a block the file could not give record by
    /// record: a corrupt chunk's messages, data past a header's count), with one example.
    pub fn skip_many(&mut self, kind: &str, n: u64, example: impl FnOnce() -> String) {
        if n == 0 {
            return;
        }
        let entry = self.skipped.entry(kind.to_owned()).or_default();
        entry.count += n;
        if entry.examples.len() < EXAMPLES {
            entry.examples.push(example());
        }
        log::debug!("skipped {n} {kind}");
    }

    /// Counts a note that is not data loss.
    pub fn note(&mut self, kind: &str) {
        *self.notes.entry(kind.to_owned()).or_default() += 1;
    }

    /// Whether anything was skipped.
    pub fn lost_data(&self) -> bool {
        self.skipped.values().any(|s| s.count > 0)
    }

    /// Total skipped records.
    pub fn skipped_count(&self) -> u64 {
        self.skipped.values().map(|s| s.count).sum()
    }

    /// Merges another report into this one.
    pub fn merge(&mut self, other: Report) {
        for (k, s) in other.skipped {
            let e = self.skipped.entry(k).or_default();
            e.count += s.count;
            for ex in s.examples {
                if e.examples.len() < EXAMPLES {
                    e.examples.push(ex);
                }
            }
        }
        for (k, n) in other.notes {
            *self.notes.entry(k).or_default() += n;
        }
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut first = true;
        for (kind, s) in &self.skipped {
            if !first {
                f.write_str("; ")?;
            }
            first = false;
            write!(f, "skipped {} {kind}", s.count)?;
            if let Some(ex) = s.examples.first() {
                write!(f, " (first: {ex})")?;
            }
        }
        for (kind, n) in &self.notes {
            if !first {
                f.write_str("; ")?;
            }
            first = false;
            write!(f, "{n} {kind}")?;
        }
        Ok(())
    }
}
