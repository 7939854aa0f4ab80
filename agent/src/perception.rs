//! In-crate perception: the ideal pass-through and the chain that stacks perception stages.

use std::sync::Arc;
use vlnbound_core::modules::ModuleErrorKind;

use vlnbound_core::{Detection, EpisodeContext, FrameSource, ModuleError, Observation, Perception, PerceptionInput};

use crate::scene::MATTERPORT_RAW;

/// Perfect perception: every ideal object of the viewpoint, in the fixed ideal order, labelled
/// with its raw name. Equivalent to ideal masking at `rho = 1`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IdealPerception {
    vocabulary: String,
}

impl IdealPerception {
    /// Ideal perception labelling in `vocabulary` (the vocabulary of `raw_name`).
    pub fn new(vocabulary: impl Into<String>) -> Self {
        Self { vocabulary: vocabulary.into() }
    }
}

impl Default for IdealPerception {
    fn default() -> Self {
        Self::new(MATTERPORT_RAW)
    }
}

impl Perception for IdealPerception {
    fn observe(&mut self, input: &PerceptionInput) -> Result<Observation, ModuleError> {
        Ok(Observation {
            vocabulary: self.vocabulary.clone(),
            detections: input.ideal.iter().map(Detection::ideal).collect(),
        })
    }
}

/// Perception stages run in sequence: stage `k + 1` receives as its `ideal` input the scene
/// objects behind stage `k`'s detections (looked up by `object_id` among the viewpoint's ideal
/// objects), with their boxes replaced by stage `k`'s boxes. That is how box drift stacks on top
/// of masking: masking drops objects, drift then perturbs only the survivors.
///
/// A detection without an `object_id`, or whose id is not among the viewpoint's ideal objects,
/// cannot be handed on as a scene object and is dropped; [`PerceptionChain::dropped`] counts them.
/// Sensor frames are passed to every stage unchanged; a chain with a [`FrameSource`] (an arm
/// whose plugins read frames) fills them in first. The chain's output is the last stage's.
pub struct PerceptionChain {
    stages: Vec<Box<dyn Perception>>,
    dropped: u64,
    frames: Option<Arc<dyn FrameSource>>,
}

impl std::fmt::Debug for PerceptionChain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PerceptionChain").field("stages", &self.stages.len()).field("dropped", &self.dropped).finish()
    }
}

impl PerceptionChain {
    /// A chain of `stages`; it must have at least one.
    pub fn new(stages: Vec<Box<dyn Perception>>) -> Result<Self, ModuleError> {
        if stages.is_empty() {
            return Err(ModuleError::bad_parameters("perception chain: `stages` is empty"));
        }
        Ok(Self { stages, dropped: 0, frames: None })
    }

    /// The same chain, its inputs given the sensor frames of `source` (rendered once per
    /// viewpoint there; the chain passes the shared turn on).
    pub fn with_frames(mut self, source: Arc<dyn FrameSource>) -> Self {
        self.frames = Some(source);
        self
    }

    /// Number of stages.
    pub fn len(&self) -> usize {
        self.stages.len()
    }

    /// Whether the chain has no stages (never true for a constructed chain).
    pub fn is_empty(&self) -> bool {
        self.stages.is_empty()
    }

    /// Detections dropped between stages since construction (no or unknown `object_id`).
    pub fn dropped(&self) -> u64 {
        self.dropped
    }
}

fn stage_error(k: usize, e: ModuleError) -> ModuleError {
    let kind: ModuleErrorKind = e.kind;
    ModuleError { kind, message: format!("perception stage {k}: {}", e.message) }
}

impl Perception for PerceptionChain {
    fn reset(&mut self, ctx: &EpisodeContext) -> Result<(), ModuleError> {
        for (k, s) in self.stages.iter_mut().enumerate() {
            s.reset(ctx).map_err(|e| stage_error(k, e))?;
        }
        Ok(())
    }

    fn observe(&mut self, input: &PerceptionInput) -> Result<Observation, ModuleError> {
        let with_frames;
        let input = match &self.frames {
            Some(source) if input.frames.is_empty() => {
                let frames = source
                    .frames(&input.scan, &input.viewpoint, &input.position_in_world)
                    .map_err(|e| ModuleError { kind: e.kind, message: format!("sensor frames: {}", e.message) })?;
                with_frames = PerceptionInput { frames, ..input.clone() };
                &with_frames
            }
            _ => input,
        };
        let (first, rest) =
            self.stages.split_first_mut().ok_or_else(|| ModuleError::failed("perception chain has no stages"))?;
        let mut obs = first.observe(input).map_err(|e| stage_error(0, e))?;
        if rest.is_empty() {
            return Ok(obs);
        }
        let mut next = PerceptionInput {
            scan: input.scan.clone(),
            viewpoint: input.viewpoint.clone(),
            t: input.t,
            position_in_world: input.position_in_world,
            heading_rad: input.heading_rad,
            ideal: Vec::with_capacity(obs.detections.len()),
            frames: input.frames.clone(),
        };
        for (k, stage) in rest.iter_mut().enumerate() {
            next.ideal.clear();
            for d in &obs.detections {
                let behind = d.object_id.as_deref().and_then(|id| input.ideal.iter().find(|o| o.id == id));
                match behind {
                    Some(o) => {
                        let mut o = o.clone();
                        o.bbox = d.bbox;
                        next.ideal.push(o);
                    }
                    None => self.dropped += 1,
                }
            }
            obs = stage.observe(&next).map_err(|e| stage_error(k + 1, e))?;
        }
        Ok(obs)
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Point3, Vector3};
    use vlnbound_core::{BoxProvenance, OrientedBox, SceneObject};

    use super::*;

    fn object(id: &str, name: &str, x: f64) -> SceneObject {
        SceneObject {
            id: id.into(),
            raw_name: name.into(),
            category: name.into(),
            nyu40: None,
            bbox: OrientedBox::axis_aligned(Point3::new(x, 0.0, 1.0), Vector3::new(1.0, 1.0, 1.0)),
            provenance: BoxProvenance::Synthetic,
            visible_from: vec!["v".into()],
        }
    }

    /// Keeps the first `k` ideal objects.
    struct KeepFirst(usize);
    impl Perception for KeepFirst {
        fn observe(&mut self, input: &PerceptionInput) -> Result<Observation, ModuleError> {
            let detections = input.ideal.iter().take(self.0).map(Detection::ideal).collect();
            Ok(Observation { vocabulary: "raw".into(), detections })
        }
    }

    /// Shifts every box by +1 m in y and invents one detection without an id.
    struct Shift;
    impl Perception for Shift {
        fn observe(&mut self, input: &PerceptionInput) -> Result<Observation, ModuleError> {
            let mut detections: Vec<Detection> = input
                .ideal
                .iter()
                .map(|o| Detection { bbox: o.bbox.translated(&Vector3::new(0.0, 1.0, 0.0)), ..Detection::ideal(o) })
                .collect();
            detections.push(Detection { object_id: None, ..detections[0].clone() });
            Ok(Observation { vocabulary: "raw".into(), detections })
        }
    }

    struct Fails;
    impl Perception for Fails {
        fn observe(&mut self, _: &PerceptionInput) -> Result<Observation, ModuleError> {
            Err(ModuleError::incompatible("needs frames"))
        }
    }

    fn input() -> PerceptionInput {
        PerceptionInput {
            scan: "s".into(),
            viewpoint: "v".into(),
            t: 0,
            position_in_world: Point3::origin(),
            heading_rad: 0.0,
            ideal: vec![object("1", "chair", 1.0), object("2", "door", 2.0), object("3", "table", 3.0)],
            frames: vlnbound_core::Frames::default(),
        }
    }

    #[test]
    fn drift_stacks_on_the_masked_subset() {
        let mut chain =
            PerceptionChain::new(vec![Box::new(KeepFirst(2)), Box::new(Shift), Box::new(KeepFirst(10))]).unwrap();
        let obs = chain.observe(&input()).unwrap();
        let ids: Vec<_> = obs.detections.iter().map(|d| d.object_id.clone().unwrap()).collect();
        assert_eq!(ids, ["1", "2"]);
        // The last stage saw the shifted boxes as its ideal input.
        assert_eq!(obs.detections[1].bbox.center, Point3::new(2.0, 1.0, 1.0));
        // Shift's id-less invention could not be handed on.
        assert_eq!(chain.dropped(), 1);
    }

    #[test]
    fn errors_name_the_stage() {
        let mut chain = PerceptionChain::new(vec![Box::new(KeepFirst(2)), Box::new(Fails)]).unwrap();
        let e = chain.observe(&input()).unwrap_err();
        assert_eq!(e.kind, ModuleErrorKind::Incompatible);
        assert!(e.message.starts_with("perception stage 1:"), "{}", e.message);
        assert!(PerceptionChain::new(vec![]).is_err());
    }

    #[test]
    fn ideal_perception_keeps_order_and_raw_names() {
        let obs = IdealPerception::default().observe(&input()).unwrap();
        assert_eq!(obs.vocabulary, MATTERPORT_RAW);
        let names: Vec<_> = obs.detections.iter().map(|d| d.label.as_str()).collect();
        assert_eq!(names, ["chair", "door", "table"]);
    }
}
