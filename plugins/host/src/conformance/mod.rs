//! The conformance suite every perception plugin passes, run against the loaded library
//! (`vlnbound plugins check`, or [`check_perception`] from a third-party plugin's tests).
//!
//! Checks, in order: `manifest` (sane, kind perception), `strict-params` (an unknown key is
//! refused naming the key), `create`, `lifecycle` (observe before reset is an error or a
//! defined answer, never a crash; reset then observe works), `determinism` (same seed, same
//! output, also after a second reset), `inside-scene` (boxes valid and finite, inside the
//! scene's bounds plus a margin, object ids among the scene's, scores in [0, 1]) and `timing`
//! (median and maximum per `observe` call). Every check runs as a job on an [`Executor`] with
//! one worker, so a hanging plugin fails its check with a timeout instead of hanging the suite.

mod scene;

use std::sync::Arc;
use std::time::{Duration, Instant};

pub use scene::Scene;
use vlnbound_core::modules::ModuleErrorKind;
use vlnbound_core::{EpisodeContext, FrameSource, Frames, ModuleError, Observation, PerceptionInput};
use vlnbound_plugin_sdk::PluginKind;

use crate::{ExecOptions, Executor, HostError, InstanceOptions, PluginLibrary, PluginPerception};

/// The key the `strict-params` check adds; no plugin should accept it.
pub const UNKNOWN_KEY: &str = "conformance_unknown_key";

/// How the suite runs.
#[derive(Debug, Clone)]
pub struct CheckOptions {
    /// The plugin's parameter table.
    pub params: serde_json::Value,
    /// The scene observed.
    pub scene: Scene,
    /// Number of timed `observe` calls.
    pub timing_calls: usize,
    /// How far outside the scene's bounds a box centre or corner may lie, metres.
    pub margin_m: f64,
    /// Per-call deadline.
    pub call_timeout: Duration,
    /// The episode seed used.
    pub seed: u64,
    /// Sensor frames of the scene's viewpoints, for plugins that read frames (the CLI renders
    /// them with the ray-cast sensor). Without it such a plugin fails the `frames` check.
    pub frames: Option<CheckFrames>,
}

/// A frame source for the suite (a newtype so that the options stay `Debug` and `Clone`).
#[derive(Clone)]
pub struct CheckFrames(pub Arc<dyn FrameSource>);

impl std::fmt::Debug for CheckFrames {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("CheckFrames(..)")
    }
}

impl Default for CheckOptions {
    fn default() -> Self {
        Self {
            params: serde_json::Value::Object(serde_json::Map::new()),
            scene: Scene::room(30),
            timing_calls: 200,
            margin_m: 1.0,
            call_timeout: Duration::from_secs(10),
            seed: 20240917,
            frames: None,
        }
    }
}

/// The outcome of one check.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckResult {
    /// Check name (`"determinism"`).
    pub name: &'static str,
    /// Whether it passed.
    pub passed: bool,
    /// What was seen (why it failed, or what the plugin did).
    pub detail: String,
}

/// Per-call time of `observe`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// Number of calls timed.
    pub calls: usize,
    /// Median.
    pub median: Duration,
    /// Maximum.
    pub max: Duration,
}

/// The suite's report.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckReport {
    /// Plugin name.
    pub plugin: String,
    /// One entry per check, in order.
    pub results: Vec<CheckResult>,
    /// The timing, when the timing check ran.
    pub timing: Option<Timing>,
}

impl CheckReport {
    /// Whether every check passed.
    pub fn passed(&self) -> bool {
        self.results.iter().all(|r| r.passed)
    }

    /// The result of the check `name`.
    pub fn get(&self, name: &str) -> Option<&CheckResult> {
        self.results.iter().find(|r| r.name == name)
    }
}

impl std::fmt::Display for CheckReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "conformance of plugin `{}`:", self.plugin)?;
        for r in &self.results {
            writeln!(f, "  {:<5} {:<14} {}", if r.passed { "ok" } else { "FAIL" }, r.name, r.detail)?;
        }
        // Said one way only, so that a count is never read as the other kind.
        let (total, failed) = (self.results.len(), self.results.iter().filter(|r| !r.passed).count());
        if failed == 0 {
            write!(f, "all {total} checks passed")
        } else {
            write!(f, "{failed} of {total} checks failed")
        }
    }
}

type Check = fn(&Ctx) -> Result<String, String>;

/// What every check job receives.
struct Ctx {
    library: PluginLibrary,
    options: CheckOptions,
    timing: std::sync::Mutex<Option<Timing>>,
}

/// Runs the suite on a perception plugin. Fails only if the executor cannot start.
pub fn check_perception(library: &PluginLibrary, options: &CheckOptions) -> Result<CheckReport, HostError> {
    let mut report = CheckReport { plugin: library.name().to_string(), results: Vec::new(), timing: None };
    let manifest = manifest_check(library);
    let kind_ok = library.kind() == PluginKind::Perception;
    report.results.push(manifest);
    if !kind_ok {
        return Ok(report);
    }
    let exec = Executor::new(ExecOptions { workers: 1, ..ExecOptions::default() })?;
    let ctx = Arc::new(Ctx { library: library.clone(), options: options.clone(), timing: std::sync::Mutex::new(None) });
    let checks: [(&'static str, Check); 6] = [
        ("strict-params", strict_params),
        ("create", create),
        ("lifecycle", lifecycle),
        ("determinism", determinism),
        ("inside-scene", inside_scene),
        ("timing", timing),
    ];
    let mut checks = checks.to_vec();
    if library.inputs().needs_frames() {
        checks.insert(2, ("frames", frames));
    }
    for (name, check) in checks {
        let job_ctx = ctx.clone();
        let outcome = exec.run(move || check(&job_ctx)).unwrap_or_else(|e| Err(e.to_string()));
        let (passed, detail) = match outcome {
            Ok(d) => (true, d),
            Err(d) => (false, d),
        };
        report.results.push(CheckResult { name, passed, detail });
    }
    report.timing = *ctx.timing.lock().unwrap_or_else(|p| p.into_inner());
    Ok(report)
}

fn manifest_check(library: &PluginLibrary) -> CheckResult {
    let m = library.manifest();
    let detail = match (crate::check_manifest(m), library.kind()) {
        (Err(e), _) => Err(e),
        (Ok(()), PluginKind::Perception) if m.description.trim().is_empty() => Err("empty description".to_string()),
        (Ok(()), PluginKind::Perception) => Ok(format!(
            "{} {} (ABI {}, SDK {}), {} parameters",
            m.name,
            m.version,
            library.hello().abi_version,
            library.hello().version,
            m.params.len()
        )),
        (Ok(()), other) => Err(format!("a {other} plugin, not a perception plugin")),
    };
    CheckResult { name: "manifest", passed: detail.is_ok(), detail: detail.unwrap_or_else(|e| e) }
}

impl Ctx {
    fn instance(&self, params: &serde_json::Value) -> Result<PluginPerception, HostError> {
        PluginPerception::new(
            &self.library,
            params,
            &InstanceOptions { call_timeout: self.options.call_timeout, ..InstanceOptions::default() },
        )
    }

    fn episode(&self) -> EpisodeContext {
        let start = self.options.scene.viewpoints.first().map(|(id, _)| id.clone()).unwrap_or_default();
        EpisodeContext {
            instr_id: "conformance_0".into(),
            scan: self.options.scene.table.scan().into(),
            instruction: "Walk past the table and stop at the door.".into(),
            start_viewpoint: start,
            heading_rad: 0.0,
            seed: self.options.seed,
        }
    }

    /// The scene's input at viewpoint `k`, with its sensor frames when the plugin reads them.
    fn input(&self, k: usize, t: u32, heading_rad: f64) -> Result<PerceptionInput, HostError> {
        let mut input = self.options.scene.input(k, t, heading_rad);
        if self.library.inputs().needs_frames()
            && let Some(CheckFrames(source)) = &self.options.frames
        {
            input.frames = source
                .frames(&input.scan, &input.viewpoint, &input.position_in_world)
                .map_err(|error| HostError::Module { plugin: "frame source".into(), method: "frames", error })?;
        }
        Ok(input)
    }

    /// Resets `p` and observes every viewpoint once, in order.
    fn run_episode(&self, p: &mut PluginPerception) -> Result<Vec<Observation>, HostError> {
        p.try_reset(&self.episode())?;
        let scene = &self.options.scene;
        (0..scene.viewpoints.len()).map(|k| p.observe_unchecked(&self.input(k, k as u32, 0.5 * k as f64)?)).collect()
    }
}

fn strict_params(c: &Ctx) -> Result<String, String> {
    let mut params = c.options.params.as_object().cloned().unwrap_or_default();
    params.insert(UNKNOWN_KEY.into(), serde_json::Value::Bool(true));
    match c.instance(&serde_json::Value::Object(params)) {
        Ok(_) => Err(format!("accepted the unknown parameter `{UNKNOWN_KEY}`")),
        Err(HostError::Module { error, .. })
            if error.kind == ModuleErrorKind::BadParameters && error.message.contains(UNKNOWN_KEY) =>
        {
            Ok(format!("refused: {}", error.message))
        }
        Err(e) => Err(format!("refused, but not as BadParameters naming `{UNKNOWN_KEY}`: {e}")),
    }
}

/// For plugins that read frames: an input without frames is refused as incompatible (not a
/// panic, not a silent empty answer from a frames-only plugin), and the rendered turn is read.
fn frames(c: &Ctx) -> Result<String, String> {
    if c.options.frames.is_none() {
        return Err("the plugin reads sensor frames, but the suite was given none (`vlnbound plugins check` \
                    renders them)"
            .into());
    }
    let mut p = c.instance(&c.options.params).map_err(|e| e.to_string())?;
    p.try_reset(&c.episode()).map_err(|e| e.to_string())?;
    let mut bare = c.options.scene.input(0, 0, 0.0);
    bare.frames = Frames::default();
    let without = match p.observe_unchecked(&bare) {
        Err(HostError::Module { error: ModuleError { kind: ModuleErrorKind::Incompatible, .. }, .. }) => {
            "refuses an input without frames as incompatible".to_string()
        }
        Ok(_) if c.library.inputs() == vlnbound_plugin_sdk::Inputs::Both => "answers without frames".to_string(),
        Ok(o) => {
            return Err(format!(
                "a frames-only plugin answered an input without frames ({} detections)",
                o.detections.len()
            ));
        }
        Err(e) => return Err(format!("an input without frames should be refused as incompatible, got: {e}")),
    };
    let input = c.input(0, 0, 0.0).map_err(|e| e.to_string())?;
    let n = input.frames.len();
    let o = p.observe_unchecked(&input).map_err(|e| format!("with {n} frames: {e}"))?;
    Ok(format!("{without}; reads a turn of {n} frames ({} detections)", o.detections.len()))
}

fn create(c: &Ctx) -> Result<String, String> {
    c.instance(&c.options.params).map(|_| format!("created with {}", c.options.params)).map_err(|e| e.to_string())
}

fn lifecycle(c: &Ctx) -> Result<String, String> {
    let mut p = c.instance(&c.options.params).map_err(|e| e.to_string())?;
    let early = match p.observe_unchecked(&c.input(0, 0, 0.0).map_err(|e| e.to_string())?) {
        Ok(o) => format!("observe before reset answers ({} detections)", o.detections.len()),
        Err(HostError::Module { error, .. }) => format!("observe before reset is an error ({:?})", error.kind),
        Err(e) => return Err(format!("observe before reset: {e}")),
    };
    c.run_episode(&mut p).map_err(|e| format!("reset then observe: {e}"))?;
    Ok(format!("{early}; reset then observe works"))
}

fn determinism(c: &Ctx) -> Result<String, String> {
    let err = |e: HostError| e.to_string();
    let mut a = c.instance(&c.options.params).map_err(err)?;
    let mut b = c.instance(&c.options.params).map_err(err)?;
    let first = c.run_episode(&mut a).map_err(err)?;
    let other = c.run_episode(&mut b).map_err(err)?;
    if !same(&first, &other) {
        return Err(format!(
            "two instances with seed {} disagree at {}",
            c.options.seed,
            first_difference(&first, &other)
        ));
    }
    let again = c.run_episode(&mut a).map_err(err)?;
    if !same(&first, &again) {
        return Err(format!(
            "a second reset with the same seed gives different output at {}",
            first_difference(&first, &again)
        ));
    }
    Ok(format!("{} observations identical across instances and resets", first.len()))
}

/// Bit-for-bit equality (so that a NaN equals the same NaN: that is the other check's job).
fn same(a: &[Observation], b: &[Observation]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| bits(x) == bits(y))
}

fn bits(o: &Observation) -> Vec<u8> {
    vlnbound_plugin_sdk::wire::encode(o).unwrap_or_default()
}

fn first_difference(a: &[Observation], b: &[Observation]) -> String {
    let k = a.iter().zip(b).position(|(x, y)| bits(x) != bits(y)).unwrap_or(a.len().min(b.len()));
    format!("viewpoint #{k}")
}

/// A box holding every point `frame` can show: the camera plus the farthest return along the
/// frustum's corner rays.
fn frame_extent(f: &vlnbound_plugin_sdk::core::SensorFrame) -> (nalgebra::Point3<f64>, nalgebra::Point3<f64>) {
    let depth = f.depth_m.iter().copied().filter(|d| d.is_finite()).fold(0.0f32, f32::max) as f64;
    let ty = (0.5 * f.vfov_rad).tan();
    let tx = ty * f64::from(f.width) / f64::from(f.height.max(1));
    let camera = f.world_from_camera.translation.vector;
    let (mut lo, mut hi) = (camera, camera);
    for (sx, sy) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
        let corner = f.world_from_camera * nalgebra::Point3::new(sx * tx * depth, sy * ty * depth, depth);
        lo = lo.inf(&corner.coords);
        hi = hi.sup(&corner.coords);
    }
    (lo.into(), hi.into())
}

fn inside_scene(c: &Ctx) -> Result<String, String> {
    let mut p = c.instance(&c.options.params).map_err(|e| e.to_string())?;
    let observations = c.run_episode(&mut p).map_err(|e| e.to_string())?;
    let bounds = c.options.scene.bounds();
    let m = nalgebra::Vector3::repeat(c.options.margin_m);
    let (mut lo, mut hi) = (bounds.min - m, bounds.max + m);
    // A detector sees what its frames show (an open floor runs to the sensor's range): that
    // region counts as the scene too.
    if c.library.inputs().needs_frames() {
        for k in 0..c.options.scene.viewpoints.len() {
            let input = c.input(k, k as u32, 0.0).map_err(|e| e.to_string())?;
            for f in input.frames.iter() {
                let (flo, fhi) = frame_extent(f);
                lo = lo.inf(&(flo - m));
                hi = hi.sup(&(fhi + m));
            }
        }
    }
    let inside = |q: &nalgebra::Point3<f64>| (0..3).all(|i| q[i] >= lo[i] && q[i] <= hi[i]);
    let ids: std::collections::BTreeSet<&str> = c.options.scene.table.objects().iter().map(|o| o.id.as_str()).collect();
    let mut problems = Vec::new();
    let mut count = 0usize;
    for (k, obs) in observations.iter().enumerate() {
        for (j, d) in obs.detections.iter().enumerate() {
            count += 1;
            let at = format!("viewpoint #{k}, detection #{j} ({})", d.label);
            if let Err(e) = d.bbox.validate() {
                problems.push(format!("{at}: {e}"));
            } else if !d.bbox.corners().iter().all(inside) {
                let [x, y, z] = [d.bbox.center.x, d.bbox.center.y, d.bbox.center.z];
                problems.push(format!(
                    "{at}: box centred at ({x:.2}, {y:.2}, {z:.2}) leaves the scene bounds + {} m",
                    c.options.margin_m
                ));
            }
            if !(d.score.is_finite() && (0.0..=1.0).contains(&d.score)) {
                problems.push(format!("{at}: score {} outside [0, 1]", d.score));
            }
            if let Some(id) = d.object_id.as_deref().filter(|id| !ids.contains(id)) {
                problems.push(format!("{at}: object id `{id}` is not in the scene"));
            }
            if let Some(iou) = d.achieved_iou.filter(|v| !(v.is_finite() && (0.0..=1.0).contains(v))) {
                problems.push(format!("{at}: achieved IoU {iou} outside [0, 1]"));
            }
        }
    }
    const SHOWN: usize = 3;
    match problems.len() {
        0 => Ok(format!("{count} detections, all inside the scene")),
        n if n <= SHOWN => Err(problems.join("; ")),
        n => Err(format!("{}; and {} more of {count} detections", problems[..SHOWN].join("; "), n - SHOWN)),
    }
}

fn timing(c: &Ctx) -> Result<String, String> {
    let mut p = c.instance(&c.options.params).map_err(|e| e.to_string())?;
    p.try_reset(&c.episode()).map_err(|e| e.to_string())?;
    let input = c.input(0, 0, 0.0).map_err(|e| e.to_string())?;
    let mut times = Vec::with_capacity(c.options.timing_calls);
    for _ in 0..c.options.timing_calls.max(1) {
        let start = Instant::now();
        p.observe_unchecked(&input).map_err(|e| e.to_string())?;
        times.push(start.elapsed());
    }
    times.sort();
    let t = Timing { calls: times.len(), median: times[times.len() / 2], max: times[times.len() - 1] };
    *c.timing.lock().unwrap_or_else(|p| p.into_inner()) = Some(t);
    Ok(format!(
        "{} calls with {} objects: median {:.1} us, max {:.1} us",
        t.calls,
        input.ideal.len(),
        t.median.as_secs_f64() * 1e6,
        t.max.as_secs_f64() * 1e6
    ))
}
