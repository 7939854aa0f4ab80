//! Predictions in the R2R submission format:
//! `[{"instr_id": "<path_id>_<k>", "trajectory": [[viewpoint, heading, elevation], ...]}, ...]`.
//!
//! [`read_predictions`] / [`write_predictions`] read and write [`Prediction`]s strictly.
//! [`read_submission`] reads a file exactly as leniently as the official evaluation
//! (`json.load` in Python): it accepts `NaN`/`Infinity` headings, ignores everything but the
//! viewpoint of each point, and only looks at the trajectory of an entry that gets scored, so
//! a problem in an ignored entry does not fail the evaluation.

use std::fmt;
use std::path::Path;

use serde::Deserialize;
use serde::de::{self, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};
use vlnbound_core::Prediction;

use crate::R2rError;

/// Reads a predictions file into [`Prediction`]s (headings and elevations must be numbers).
pub fn read_predictions(path: &Path) -> Result<Vec<Prediction>, R2rError> {
    Ok(vlnbound_io::json::read_json(path)?)
}

/// Writes predictions atomically in the submission format (compact JSON, as the official
/// agents write it).
pub fn write_predictions(path: &Path, predictions: &[Prediction]) -> Result<(), R2rError> {
    let bytes =
        serde_json::to_vec(predictions).map_err(|e| R2rError::invalid(path, format!("cannot serialise JSON: {e}")))?;
    Ok(vlnbound_io::write_atomic(path, &bytes)?)
}

/// A submission read the way the official evaluation reads it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Submission {
    /// Entries in file order.
    pub entries: Vec<SubmissionEntry>,
}

/// One entry of a submission.
#[derive(Debug, Clone, PartialEq)]
pub struct SubmissionEntry {
    /// The instr_id, or `None` when it is not a string (such an entry matches no instruction).
    pub instr_id: Option<String>,
    /// The trajectory as submitted.
    pub trajectory: SubmittedTrajectory,
}

/// The `trajectory` of a submission entry.
#[derive(Debug, Clone, PartialEq)]
pub enum SubmittedTrajectory {
    /// The viewpoint of every point, in order.
    Points(Vec<String>),
    /// Not a list of `[viewpoint, ...]` points; says what is wrong.
    Malformed(String),
    /// The entry has no `trajectory` key.
    Missing,
}

/// Reads a submission file (see the module docs for how lenient it is).
pub fn read_submission(path: &Path) -> Result<Submission, R2rError> {
    let bytes = vlnbound_io::json::read_bytes(path)?;
    match serde_json::from_slice::<Vec<SubmissionEntry>>(&bytes) {
        Ok(entries) => Ok(Submission { entries }),
        Err(first) => {
            // Python's json accepts NaN and Infinity (e.g. a NaN heading): so do we.
            let tokens = vlnbound_io::json::find_non_finite(&bytes);
            if tokens.is_empty() {
                return Err(R2rError::json(path, first));
            }
            let fixed = vlnbound_io::json::replace_non_finite(&bytes, &tokens);
            serde_json::from_slice::<Vec<SubmissionEntry>>(&fixed)
                .map(|entries| Submission { entries })
                .map_err(|_| R2rError::json(path, first))
        }
    }
}

impl Submission {
    /// A submission of the given predictions (for tests and in-process scoring).
    pub fn from_predictions(predictions: &[Prediction]) -> Self {
        let entries = predictions
            .iter()
            .map(|p| SubmissionEntry {
                instr_id: Some(p.instr_id.clone()),
                trajectory: SubmittedTrajectory::Points(p.trajectory.iter().map(|t| t.viewpoint.clone()).collect()),
            })
            .collect();
        Self { entries }
    }
}

impl<'de> Deserialize<'de> for SubmissionEntry {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct EntryVisitor;
        impl<'de> Visitor<'de> for EntryVisitor {
            type Value = SubmissionEntry;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("an object {\"instr_id\": ..., \"trajectory\": [...]}")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut instr_id: Option<Option<String>> = None;
                let mut trajectory = SubmittedTrajectory::Missing;
                while let Some(key) = map.next_key::<String>()? {
                    match key.as_str() {
                        "instr_id" => instr_id = Some(map.next_value::<AnyString>()?.0),
                        "trajectory" => trajectory = map.next_value::<TrajectoryField>()?.0,
                        _ => {
                            map.next_value::<IgnoredAny>()?;
                        }
                    }
                }
                let instr_id = instr_id.ok_or_else(|| de::Error::missing_field("instr_id"))?;
                Ok(SubmissionEntry { instr_id, trajectory })
            }
        }
        d.deserialize_map(EntryVisitor)
    }
}

/// Visitor methods for the non-string scalars (bool, numbers, null), each returning
/// `$make(description)`.
macro_rules! scalars_give {
    ($ty:ty, $make:expr) => {
        fn visit_bool<E: de::Error>(self, _: bool) -> Result<$ty, E> {
            Ok($make("a boolean"))
        }
        fn visit_i64<E: de::Error>(self, _: i64) -> Result<$ty, E> {
            Ok($make("a number"))
        }
        fn visit_u64<E: de::Error>(self, _: u64) -> Result<$ty, E> {
            Ok($make("a number"))
        }
        fn visit_f64<E: de::Error>(self, _: f64) -> Result<$ty, E> {
            Ok($make("a number"))
        }
        fn visit_unit<E: de::Error>(self) -> Result<$ty, E> {
            Ok($make("null"))
        }
    };
}

/// Any JSON value; `Some` when it is a string.
struct AnyString(Option<String>);

impl<'de> Deserialize<'de> for AnyString {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = AnyString;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("any JSON value")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<AnyString, E> {
                Ok(AnyString(Some(v.to_string())))
            }
            fn visit_string<E: de::Error>(self, v: String) -> Result<AnyString, E> {
                Ok(AnyString(Some(v)))
            }
            scalars_give!(AnyString, |_what| AnyString(None));
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<AnyString, A::Error> {
                while seq.next_element::<IgnoredAny>()?.is_some() {}
                Ok(AnyString(None))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<AnyString, A::Error> {
                while map.next_entry::<IgnoredAny, IgnoredAny>()?.is_some() {}
                Ok(AnyString(None))
            }
        }
        d.deserialize_any(V)
    }
}

/// A trajectory point: `Some(viewpoint)` for a list whose first element is a string.
struct PointField(Option<String>);

impl<'de> Deserialize<'de> for PointField {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = PointField;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a point [viewpoint, heading, elevation]")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<PointField, A::Error> {
                let first = seq.next_element::<AnyString>()?.and_then(|s| s.0);
                while seq.next_element::<IgnoredAny>()?.is_some() {}
                Ok(PointField(first))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<PointField, A::Error> {
                while map.next_entry::<IgnoredAny, IgnoredAny>()?.is_some() {}
                Ok(PointField(None))
            }
            fn visit_str<E: de::Error>(self, _: &str) -> Result<PointField, E> {
                Ok(PointField(None))
            }
            scalars_give!(PointField, |_what| PointField(None));
        }
        d.deserialize_any(V)
    }
}

/// The `trajectory` value of an entry.
struct TrajectoryField(SubmittedTrajectory);

fn not_a_list(what: &str) -> TrajectoryField {
    TrajectoryField(SubmittedTrajectory::Malformed(format!("is {what}, not a list of points")))
}

impl<'de> Deserialize<'de> for TrajectoryField {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = TrajectoryField;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a list of points")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<TrajectoryField, A::Error> {
                let mut points = Vec::with_capacity(seq.size_hint().unwrap_or(8));
                let mut bad: Option<usize> = None;
                while let Some(PointField(p)) = seq.next_element::<PointField>()? {
                    match p {
                        Some(vp) => points.push(vp),
                        None => bad = bad.or(Some(points.len())),
                    }
                }
                Ok(TrajectoryField(match bad {
                    None => SubmittedTrajectory::Points(points),
                    Some(k) => {
                        SubmittedTrajectory::Malformed(format!("point {k} is not a list starting with a viewpoint id"))
                    }
                }))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<TrajectoryField, A::Error> {
                while map.next_entry::<IgnoredAny, IgnoredAny>()?.is_some() {}
                Ok(not_a_list("an object"))
            }
            fn visit_str<E: de::Error>(self, _: &str) -> Result<TrajectoryField, E> {
                Ok(not_a_list("a string"))
            }
            scalars_give!(TrajectoryField, not_a_list);
        }
        d.deserialize_any(V)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vlnbound_core::TrajectoryPoint;

    #[test]
    fn predictions_round_trip_and_read_as_a_submission() {
        let dir = std::env::temp_dir().join(format!("vlnbound-r2r-preds-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("preds.json");
        let preds = vec![Prediction {
            instr_id: "7_1".into(),
            trajectory: vec![
                TrajectoryPoint { viewpoint: "a".into(), heading_rad: 1.25, elevation_rad: -0.5 },
                TrajectoryPoint::at("b"),
            ],
        }];
        write_predictions(&path, &preds).unwrap();
        assert_eq!(read_predictions(&path).unwrap(), preds);
        let sub = read_submission(&path).unwrap();
        assert_eq!(sub, Submission::from_predictions(&preds));
        assert_eq!(sub.entries[0].trajectory, SubmittedTrajectory::Points(vec!["a".into(), "b".into()]));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn lenient_reading_classifies_odd_entries() {
        let text = br#"[{"instr_id": 3, "trajectory": [["a"]]}, {"instr_id": "1_0", "extra": {"x": [1]}},
                        {"instr_id": "1_1", "trajectory": "abc"}, {"instr_id": "1_2", "trajectory": [["a", NaN], [5]]}]"#;
        let tokens = vlnbound_io::json::find_non_finite(text);
        let entries: Vec<SubmissionEntry> =
            serde_json::from_slice(&vlnbound_io::json::replace_non_finite(text, &tokens)).unwrap();
        assert_eq!(entries[0].instr_id, None);
        assert_eq!(entries[1].trajectory, SubmittedTrajectory::Missing);
        assert!(matches!(&entries[2].trajectory, SubmittedTrajectory::Malformed(w) if w.contains("a string")));
        assert!(matches!(&entries[3].trajectory, SubmittedTrajectory::Malformed(w) if w.contains("point 1")));
        let e = serde_json::from_slice::<Vec<SubmissionEntry>>(br#"[{"trajectory": []}]"#).unwrap_err();
        assert!(e.to_string().contains("instr_id"), "{e}");
    }
}
