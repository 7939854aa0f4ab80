//! Progress of a run: one bar per arm with its running SR on a terminal; periodic log lines
//! otherwise (CI logs, pipes).

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Tracks finished episodes per arm.
pub struct Progress {
    bars: Option<(MultiProgress, ProgressBar, Vec<ProgressBar>)>,
    names: Vec<String>,
    done: Vec<(usize, usize)>,
    /// Episode runs per arm that failed on a plugin call past its deadline.
    timed_out: Vec<usize>,
    /// The experiment's call deadline, for the message.
    call_timeout: Option<Duration>,
    total: usize,
    finished: usize,
    started: Instant,
    last_line: Instant,
    quiet: bool,
}

impl Progress {
    /// Progress over `per_arm` episode runs of each arm (`names`), `already` finished before.
    pub fn new(
        names: &[String],
        per_arm: &[usize],
        already: &[(usize, usize)],
        call_timeout: Option<Duration>,
        quiet: bool,
    ) -> Self {
        let total: usize = per_arm.iter().sum();
        let finished: usize = already.iter().map(|d| d.0).sum();
        let bars = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let mp = MultiProgress::with_draw_target(ProgressDrawTarget::stderr_with_hz(8));
            let style = ProgressStyle::with_template("{prefix:>32} {bar:24} {pos}/{len} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar());
            let overall_style =
                ProgressStyle::with_template("{prefix:>32} {bar:24} {pos}/{len} {elapsed_precise} ETA {eta}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar());
            let overall = mp.add(ProgressBar::new(total as u64).with_style(overall_style).with_prefix("all arms"));
            overall.set_position(finished as u64);
            let arms = names
                .iter()
                .zip(per_arm)
                .zip(already)
                .map(|((n, len), d)| {
                    let b = mp.add(ProgressBar::new(*len as u64).with_style(style.clone()).with_prefix(short(n, 32)));
                    b.set_position(d.0 as u64);
                    b.set_message(arm_text(*d, 0));
                    b
                })
                .collect();
            (mp, overall, arms)
        });
        let now = Instant::now();
        Self {
            bars,
            names: names.to_vec(),
            done: already.to_vec(),
            timed_out: vec![0; names.len()],
            call_timeout,
            total,
            finished,
            started: now,
            last_line: now,
            quiet,
        }
    }

    /// One more episode of arm `arm` finished; `timed_out` when it failed on a plugin call
    /// past its deadline.
    pub fn finish(&mut self, arm: usize, success: bool, timed_out: bool) {
        self.finished += 1;
        self.done[arm].0 += 1;
        self.done[arm].1 += success as usize;
        if timed_out {
            self.timed_out[arm] += 1;
            if self.timed_out[arm] == 1 {
                // Once per arm, whatever the output mode: a hang costs a deadline per episode.
                let limit = self.call_timeout.map_or("none".into(), |d| format!("{:.1} s", d.as_secs_f64()));
                tracing::warn!(
                    "arm `{}`: a plugin call timed out (deadline {limit}, `experiment.call_timeout_s`); \
                     each further hang costs an episode that long",
                    self.names[arm]
                );
            }
        }
        match &self.bars {
            Some((_, overall, arms)) => {
                overall.inc(1);
                arms[arm].inc(1);
                arms[arm].set_message(arm_text(self.done[arm], self.timed_out[arm]));
            }
            None if !self.quiet && self.last_line.elapsed() >= Duration::from_secs(5) => {
                self.last_line = Instant::now();
                let rate = self.finished as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
                let eta = (self.total - self.finished) as f64 / rate.max(1e-9);
                eprintln!(
                    "[vlnbound run] {}/{} episode runs ({:.0}%), ETA {:.0} s{}",
                    self.finished,
                    self.total,
                    100.0 * self.finished as f64 / self.total.max(1) as f64,
                    eta,
                    self.timeout_note()
                );
            }
            None => {}
        }
    }

    /// Clears the bars.
    pub fn close(self) {
        if let Some((mp, overall, arms)) = self.bars {
            for b in arms {
                b.finish();
            }
            overall.finish();
            let _ = mp.clear();
        }
    }
}

impl Progress {
    /// `; timed out: arm `a` 3, arm `b` 1` when calls timed out, else empty.
    fn timeout_note(&self) -> String {
        let arms: Vec<String> = self
            .names
            .iter()
            .zip(&self.timed_out)
            .filter(|(_, n)| **n > 0)
            .map(|(name, n)| format!("arm `{name}` {n}"))
            .collect();
        if arms.is_empty() { String::new() } else { format!("; plugin calls timed out: {}", arms.join(", ")) }
    }
}

/// An arm bar's message: running SR, and the timed-out episode runs when there are any.
fn arm_text((n, successes): (usize, usize), timed_out: usize) -> String {
    let sr = sr_text(successes, n);
    if timed_out == 0 { sr } else { format!("{sr}  {timed_out} timed out") }
}

fn sr_text(successes: usize, n: usize) -> String {
    if n == 0 { "SR  -".into() } else { format!("SR {:5.1}", 100.0 * successes as f64 / n as f64) }
}

fn short(name: &str, width: usize) -> String {
    if name.chars().count() <= width {
        return name.to_string();
    }
    let tail: String = name.chars().rev().take(width - 1).collect::<Vec<_>>().into_iter().rev().collect();
    format!("…{tail}")
}
