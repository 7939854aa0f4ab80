//! Sensor frames for the arms whose perception plugins read them: the ray-cast sensor renders
//! a viewpoint's turn on first use, and a byte-bounded LRU cache keeps it for every later call
//! at that viewpoint (every arm, every worker, every revisit share one allocation, which is
//! also what lets the plugin host skip re-sending it).
//!
//! Architecture Invariant: frames are rendered only for arms that need them; an arm that needs
//! them on a scan without geometry is refused before the run.

use std::collections::{BTreeMap, HashMap};
use std::sync::Mutex;

use nalgebra::Point3;
use vlnbound_core::{FrameSource, Frames, ModuleError};
use vlnbound_sensor::{Sensor, SensorConfig, SensorScene};

use super::{ExperimentEpisodes, Geometry};
use crate::HarnessError;

/// Default frame cache size (about 90 turns at the default 160x120, 40 frames).
pub const DEFAULT_CACHE_MB: usize = 512;

/// A sensor over the experiment's scenes, with a cache of rendered turns.
pub struct SensorFrames {
    sensor: Sensor,
    scenes: BTreeMap<String, SensorScene>,
    cache: Mutex<TurnCache>,
}

/// Rendered turns by (scan, viewpoint), least recently used evicted past `capacity_bytes`.
struct TurnCache {
    turns: HashMap<(String, String), (Frames, u64)>,
    bytes: usize,
    capacity_bytes: usize,
    clock: u64,
    renders: u64,
    hits: u64,
}

/// Counters of a frame source, for reports and benchmarks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameStats {
    /// Turns rendered.
    pub renders: u64,
    /// Calls served from the cache.
    pub hits: u64,
    /// Turns held now.
    pub cached_turns: usize,
    /// Bytes of pixels held now.
    pub cached_bytes: usize,
}

impl SensorFrames {
    /// A sensor over the geometry of `scans` (every one must have geometry: `who` names the
    /// arm and plugin that need frames, for the error).
    pub fn new(
        config: &SensorConfig,
        cache_bytes: usize,
        episodes: &ExperimentEpisodes,
        who: &str,
    ) -> Result<Self, HarnessError> {
        let mut scenes = BTreeMap::new();
        for scan in episodes.scenes.keys() {
            scenes.insert(scan.clone(), scene_of(&episodes.geometry, scan, who)?);
        }
        Self::from_scenes(config, cache_bytes, scenes)
    }

    /// A sensor over the given solid scenes, by scan id.
    pub fn from_scenes(
        config: &SensorConfig,
        cache_bytes: usize,
        scenes: BTreeMap<String, SensorScene>,
    ) -> Result<Self, HarnessError> {
        let sensor = Sensor::new(config.clone()).map_err(|e| HarnessError::Other(format!("sensor: {e}")))?;
        let cache =
            TurnCache { turns: HashMap::new(), bytes: 0, capacity_bytes: cache_bytes, clock: 0, renders: 0, hits: 0 };
        Ok(Self { sensor, scenes, cache: Mutex::new(cache) })
    }

    /// What the cache did so far.
    pub fn stats(&self) -> FrameStats {
        let c = self.cache.lock().unwrap_or_else(|p| p.into_inner());
        FrameStats { renders: c.renders, hits: c.hits, cached_turns: c.turns.len(), cached_bytes: c.bytes }
    }
}

/// The solid geometry of `scan`, or the refusal naming who needs it.
pub(crate) fn scene_of(geometry: &Geometry, scan: &str, who: &str) -> Result<SensorScene, HarnessError> {
    let refuse = |why: String| {
        HarnessError::Other(format!(
            "{who} needs sensor frames, but scan `{scan}` has no geometry to render ({why}); only \
             synthetic houses and scans with annotated boxes (5q7pvUzZiYa) can be rendered"
        ))
    };
    match geometry {
        Geometry::Synthetic(world) => {
            let house = world.house(scan).ok_or_else(|| refuse("not a house of the synthetic world".into()))?;
            SensorScene::from_synth_house(house).map_err(|e| refuse(e.to_string()))
        }
        Geometry::Data(dir) => vlnbound_sensor::real::load_annotated_scene(dir, scan, true)
            .map(|(scene, _)| scene)
            .map_err(|e| refuse(e.to_string())),
    }
}

impl FrameSource for SensorFrames {
    fn frames(&self, scan: &str, viewpoint: &str, position_in_world: &Point3<f64>) -> Result<Frames, ModuleError> {
        let key = (scan.to_string(), viewpoint.to_string());
        {
            let mut c = self.cache.lock().unwrap_or_else(|p| p.into_inner());
            c.clock += 1;
            let now = c.clock;
            if let Some((frames, used)) = c.turns.get_mut(&key) {
                *used = now;
                let frames = frames.clone();
                c.hits += 1;
                return Ok(frames);
            }
        }
        // Rendered outside the lock: workers at other viewpoints render in parallel.
        let scene = self
            .scenes
            .get(scan)
            .ok_or_else(|| ModuleError::failed(format!("scan `{scan}` has no geometry for the sensor")))?;
        let turn = self
            .sensor
            .render_turn(scene, scan, viewpoint, position_in_world)
            .map_err(|e| ModuleError::failed(e.to_string()))?;
        Ok(self.insert(key, Frames::new(turn.frames), true))
    }
}

impl SensorFrames {
    /// Keeps a turn rendered elsewhere with this sensor's settings (the sensor-visible ideal
    /// sets render every viewpoint once already), so the arms that read frames find it.
    pub fn seed(&self, scan: &str, viewpoint: &str, frames: Frames) {
        self.insert((scan.to_string(), viewpoint.to_string()), frames, false);
    }

    /// Inserts a turn (counted as a render when `rendered`), evicting the least recently used
    /// past the capacity; another copy already there wins, so all share one.
    fn insert(&self, key: (String, String), frames: Frames, rendered: bool) -> Frames {
        let mut c = self.cache.lock().unwrap_or_else(|p| p.into_inner());
        c.renders += u64::from(rendered);
        c.clock += 1;
        let now = c.clock;
        if let Some((existing, used)) = c.turns.get_mut(&key) {
            *used = now;
            return existing.clone();
        }
        c.bytes += frames.pixel_bytes();
        c.turns.insert(key.clone(), (frames.clone(), now));
        while c.bytes > c.capacity_bytes && c.turns.len() > 1 {
            let oldest =
                c.turns.iter().filter(|(k, _)| **k != key).min_by_key(|(_, (_, used))| *used).map(|(k, _)| k.clone());
            let Some(oldest) = oldest else { break };
            if let Some((f, _)) = c.turns.remove(&oldest) {
                c.bytes -= f.pixel_bytes();
            }
        }
        frames
    }
}
