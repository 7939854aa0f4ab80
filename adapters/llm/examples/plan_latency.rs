//! Measures the `llm` planner on a running OpenAI-compatible server: prompt and completion
//! tokens (from the server's `usage`) and wall latency per call, for each constraint mode,
//! with the response cache off so every call reaches the server.
//!
//! ```sh
//! eval "$(scripts/llm-server.sh start)"
//! cargo run -p vlnbound-llm --example plan_latency -- 8
//! ```
//! The argument is the number of calls per mode (default 8). Inputs vary the step, heading,
//! candidates and visible objects, so consecutive prompts differ as they do in an episode.

use std::time::Instant;

use nalgebra::{Point3, Vector3};
use vlnbound_core::modules::PlanReason;
use vlnbound_core::{Candidate, Detection, EpisodeContext, OrientedBox, Planner, PlannerInput, TemporalObjectGraph};
use vlnbound_llm::{ConstraintMode, LlmConfig, LlmPlanner, LlmPlannerConfig};

const LABELS: [&str; 10] = ["door", "sofa", "table", "chair", "bed", "lamp", "picture", "stairs", "sink", "plant"];

fn input(k: usize) -> PlannerInput {
    let mut graph = TemporalObjectGraph::new();
    let t = 1 + k % 5;
    for i in 0..=t {
        graph.push(format!("vp{i}"), (0..3).map(|j| LABELS[(i * 3 + j + k) % LABELS.len()]));
    }
    let det = |l: &str| Detection {
        object_id: None,
        label: l.into(),
        score: 1.0,
        bbox: OrientedBox::axis_aligned(Point3::new(1.0, 1.0, 1.0), Vector3::new(1.0, 1.0, 1.0)),
        achieved_iou: None,
    };
    let candidates = (0..3 + k % 3)
        .map(|c| Candidate {
            viewpoint: format!("n{k}_{c}"),
            heading_rad: (c as f64 * 1.7 + k as f64) % std::f64::consts::TAU,
            distance_m: 1.5 + 0.3 * c as f64,
            rise_m: 0.0,
            objects: vec![LABELS[(c + k) % LABELS.len()].into()],
            further: vec![],
        })
        .collect();
    PlannerInput {
        t: t as u32,
        viewpoint: format!("vp{t}"),
        heading_rad: 0.4 * k as f64,
        graph,
        detections: (0..4).map(|j| det(LABELS[(j * 2 + k) % LABELS.len()])).collect(),
        candidates,
        visited: (0..t).map(|i| format!("vp{i}")).collect(),
        reason: PlanReason::SubgoalDone,
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() { f64::NAN } else { v[v.len() / 2] }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let base_url = std::env::var("VLNBOUND_LLM_BASE_URL")
        .map_err(|_| "set VLNBOUND_LLM_BASE_URL (scripts/llm-server.sh start)")?;
    let n: usize = std::env::args().nth(1).map(|a| a.parse()).transpose()?.unwrap_or(8);
    let ctx = EpisodeContext {
        instr_id: "latency_0".into(),
        scan: "none".into(),
        instruction: "Walk past the sofa, go through the door and stop next to the table.".into(),
        start_viewpoint: "vp0".into(),
        heading_rad: 0.0,
        seed: 0,
    };
    for mode in [ConstraintMode::JsonSchema, ConstraintMode::Grammar] {
        let client =
            LlmConfig { base_url: base_url.clone(), constraint: mode, timeout_s: 300.0, ..LlmConfig::default() };
        let mut planner = LlmPlanner::new(LlmPlannerConfig { client, ..LlmPlannerConfig::default() })?;
        planner.reset(&ctx)?;
        let (mut prompt, mut completion, mut latency) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..n {
            let start = Instant::now();
            let out = planner.plan(&input(k))?;
            let s = start.elapsed().as_secs_f64();
            println!(
                "{mode:?} call {k}: {} prompt + {} completion tokens, {s:.2} s, fallback {}",
                out.usage.prompt_tokens, out.usage.completion_tokens, out.usage.fallback
            );
            prompt.push(out.usage.prompt_tokens as f64);
            completion.push(out.usage.completion_tokens as f64);
            latency.push(s);
        }
        let max_prompt = prompt.iter().copied().fold(0.0, f64::max);
        println!(
            "{mode:?}: median {} prompt tokens (max {max_prompt}), median {} completion tokens, median {:.2} s per call over {n} calls; {} fallbacks",
            median(&mut prompt),
            median(&mut completion),
            median(&mut latency),
            planner.episode_usage().fallbacks
        );
    }
    Ok(())
}
