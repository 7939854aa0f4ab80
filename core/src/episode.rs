//! Episodes (one per instruction), trajectories and predictions in the R2R submission format.

use std::fmt;
use std::str::FromStr;

use serde::de::{self, SeqAccess, Visitor};
use serde::ser::SerializeTuple;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::CoreError;

/// A dataset split of R2R (or of a synthetic world written in the same layout).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Split {
    /// Training split.
    Train,
    /// Validation on scans seen in training.
    ValSeen,
    /// Validation on unseen scans (the paper's split).
    ValUnseen,
    /// Test split; has no `distance` field and no reference path end.
    Test,
}

impl Split {
    /// All splits in canonical order.
    pub const ALL: [Split; 4] = [Split::Train, Split::ValSeen, Split::ValUnseen, Split::Test];

    /// The split's name as used in file names (`val_unseen`).
    pub fn as_str(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::ValSeen => "val_seen",
            Split::ValUnseen => "val_unseen",
            Split::Test => "test",
        }
    }

    /// The R2R file name of this split (`R2R_val_unseen.json`).
    pub fn file_name(self) -> String {
        format!("R2R_{}.json", self.as_str())
    }
}

impl fmt::Display for Split {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Split {
    type Err = CoreError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Split::ALL.into_iter().find(|x| x.as_str() == s).ok_or_else(|| CoreError::Invalid {
            what: "split".into(),
            detail: format!("`{s}` is not one of train, val_seen, val_unseen, test"),
        })
    }
}

/// One navigation episode: one instruction of one R2R path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Episode {
    /// `"<path_id>_<k>"`, `k` indexing the path's instructions.
    pub instr_id: String,
    /// The R2R path id.
    pub path_id: u64,
    /// Scan (house) id.
    pub scan: String,
    /// The instruction text.
    pub instruction: String,
    /// Start heading in radians (Matterport convention).
    pub heading_rad: f64,
    /// Reference path: viewpoint ids from start to goal (only the start for the test split).
    pub path: Vec<String>,
    /// Length of the reference path in metres as given by the dataset (absent for test).
    pub distance_m: Option<f64>,
}

impl Episode {
    /// The start viewpoint.
    pub fn start(&self) -> &str {
        &self.path[0]
    }

    /// The goal viewpoint (the reference path's last viewpoint).
    pub fn goal(&self) -> &str {
        &self.path[self.path.len() - 1]
    }

    /// What every module is reset with for this episode under `seed`.
    pub fn context(&self, seed: u64) -> crate::EpisodeContext {
        crate::EpisodeContext {
            instr_id: self.instr_id.clone(),
            scan: self.scan.clone(),
            instruction: self.instruction.clone(),
            start_viewpoint: self.start().to_string(),
            heading_rad: self.heading_rad,
            seed,
        }
    }
}

/// One point of a trajectory: the viewpoint and the agent's heading and elevation there.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryPoint {
    /// Viewpoint id.
    pub viewpoint: String,
    /// Heading in radians.
    pub heading_rad: f64,
    /// Elevation in radians.
    pub elevation_rad: f64,
}

impl TrajectoryPoint {
    /// A point with zero heading and elevation.
    pub fn at(viewpoint: impl Into<String>) -> Self {
        Self { viewpoint: viewpoint.into(), heading_rad: 0.0, elevation_rad: 0.0 }
    }
}

/// A trajectory: every viewpoint the agent passed, in order, the start included.
pub type Trajectory = Vec<TrajectoryPoint>;

/// One entry of an R2R submission: `{"instr_id": ..., "trajectory": [[vp, heading, elevation], ...]}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Prediction {
    /// Instruction id.
    pub instr_id: String,
    /// The trajectory.
    pub trajectory: Trajectory,
}

impl Serialize for TrajectoryPoint {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(3)?;
        t.serialize_element(&self.viewpoint)?;
        t.serialize_element(&self.heading_rad)?;
        t.serialize_element(&self.elevation_rad)?;
        t.end()
    }
}

impl<'de> Deserialize<'de> for TrajectoryPoint {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = TrajectoryPoint;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("an array [viewpoint, heading, elevation] (heading and elevation optional)")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let viewpoint: String = seq.next_element()?.ok_or_else(|| de::Error::invalid_length(0, &self))?;
                let heading_rad: f64 = seq.next_element()?.unwrap_or(0.0);
                let elevation_rad: f64 = seq.next_element()?.unwrap_or(0.0);
                // The official evaluator reads only the viewpoint; extra elements are tolerated.
                while seq.next_element::<de::IgnoredAny>()?.is_some() {}
                Ok(TrajectoryPoint { viewpoint, heading_rad, elevation_rad })
            }
        }
        d.deserialize_seq(V)
    }
}
