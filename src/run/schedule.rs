//! Dispatch of work items in chunks of one scan and one arm.
//!
//! A chunk runs its items in order on one worker, so each plugin instance sees each viewpoint
//! of the scan for the first time once (first visits are what cost at the plugin boundary),
//! and results stream back item by item. When a chunk fails (a plugin call timed out or the
//! job panicked), the item it was on is recorded as failed and the items after it go out as a
//! new chunk; the old job is cancelled and anything it still sends is ignored.
//!
//! **Circuit breaker.** When `experiment.max_consecutive_failures` results of one arm in a row
//! (in the order they arrive) are failures, the arm stops: its chunks are cancelled, and every
//! item they had not run is recorded as failed with a reason starting [`NOT_RUN`], which names
//! the breaker and the last failure. `--resume` runs those items. Which items were still
//! unrun when the breaker tripped depends on timing with several workers, so a stopped arm's
//! records are the one exception to byte-identical results.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, mpsc};

use vlnbound_plugin_host::Executor;

use super::ExperimentEpisodes;
use super::job::{JobContext, JobOutput, WorkItem};
use super::record::NOT_RUN;

/// The longest a finished result waits before it is committed to the journal.
const COMMIT_INTERVAL: std::time::Duration = std::time::Duration::from_millis(3);

/// An item that finished (possibly as a failed episode), handed to the runner.
pub(crate) struct Finished {
    /// The item.
    pub item: WorkItem,
    /// What its job produced.
    pub output: JobOutput,
}

/// What a chunk's job sends back, tagged with the chunk's id.
// One message per episode moves through the channel: boxing the large variant would only add
// an allocation per episode.
#[allow(clippy::large_enum_variant)]
enum Msg {
    Item(usize, WorkItem, JobOutput),
    Ended(usize, Option<String>),
}

struct Chunk {
    items: Vec<WorkItem>,
    received: usize,
    cancel: Arc<AtomicBool>,
    live: bool,
}

/// The chunks handed to the executor, by id (their index), and how many are still running.
struct Dispatch<'a> {
    executor: &'a Executor,
    ctx: &'a Arc<JobContext>,
    tx: mpsc::Sender<Msg>,
    chunks: Vec<Chunk>,
    live: usize,
    breaker: Breaker,
}

/// Per arm: failed results in a row, and once stopped, the note its skipped items carry.
struct Breaker {
    limit: u32,
    streak: Vec<u32>,
    stopped: Vec<Option<String>>,
}

impl Breaker {
    fn new(limit: u32, arms: usize) -> Self {
        Self { limit, streak: vec![0; arms], stopped: vec![None; arms] }
    }

    /// Counts one result; `true` when it stops its arm now.
    fn count(&mut self, ctx: &JobContext, f: &Finished) -> bool {
        let arm = f.item.arm;
        if self.limit == 0 || self.stopped[arm].is_some() {
            return false;
        }
        if !f.output.result.failed() {
            self.streak[arm] = 0;
            return false;
        }
        self.streak[arm] += 1;
        if self.streak[arm] < self.limit {
            return false;
        }
        let last = f.output.result.failure.as_deref().unwrap_or_default();
        let name = &ctx.exp.arms[arm].name;
        self.stopped[arm] = Some(format!(
            "{NOT_RUN}arm `{name}` stopped after {} failed episode runs in a row \
             (experiment.max_consecutive_failures); the last: {last}",
            self.limit
        ));
        tracing::error!("arm `{name}`: stopped after {} failed episode runs in a row; the last: {last}", self.limit);
        true
    }
}

/// Runs `items` on `executor`; `on_batch` receives the items that finished together (a group
/// of results to commit at once) and may fail, which stops the run.
pub(crate) fn run_chunked<E>(
    executor: &Executor,
    ctx: &Arc<JobContext>,
    world: &ExperimentEpisodes,
    items: Vec<WorkItem>,
    mut on_batch: impl FnMut(Vec<Finished>) -> Result<(), E>,
) -> Result<(), E> {
    let (tx, rx) = mpsc::channel::<Msg>();
    let breaker = Breaker::new(ctx.exp.max_consecutive_failures, ctx.exp.arms.len());
    let mut dispatch = Dispatch { executor, ctx, tx, chunks: Vec::new(), live: 0, breaker };
    for chunk in by_scan_and_arm(world, items) {
        dispatch.submit(chunk);
    }
    while dispatch.live > 0 {
        let Ok(first) = rx.recv() else { break };
        let mut msgs = vec![first];
        while msgs.len() < 4096 {
            match rx.try_recv() {
                Ok(m) => msgs.push(m),
                Err(_) => break,
            }
        }
        let mut finished = Vec::with_capacity(msgs.len());
        let mut resubmit = Vec::new();
        for m in msgs {
            dispatch.receive(m, &mut finished, &mut resubmit);
        }
        for f in &finished {
            if dispatch.breaker.count(ctx, f) {
                dispatch.cancel_arm(f.item.arm);
            }
        }
        for chunk in resubmit {
            match chunk.first().and_then(|it| dispatch.breaker.stopped[it.arm].clone()) {
                Some(note) => finished.extend(chunk.into_iter().map(|item| dispatch.not_run(item, &note))),
                None => dispatch.submit(chunk),
            }
        }
        on_batch(finished)?;
        // Let results pile up for a moment: senders do not wake a receiver that is not
        // waiting, so this turns one wake-up and two writes per episode into a few per batch.
        std::thread::sleep(COMMIT_INTERVAL);
    }
    Ok(())
}

/// Splits `items` into chunks of one scan and one arm, in the order of their first items
/// (`items` is episode-major, and so is the chunk order at that granularity).
fn by_scan_and_arm(world: &ExperimentEpisodes, items: Vec<WorkItem>) -> Vec<Vec<WorkItem>> {
    let mut order: Vec<(String, usize)> = Vec::new();
    let mut groups: BTreeMap<(String, usize), Vec<WorkItem>> = BTreeMap::new();
    for it in items {
        let key = (world.episodes[it.episode].scan.clone(), it.arm);
        let g = groups.entry(key.clone()).or_default();
        if g.is_empty() {
            order.push(key);
        }
        g.push(it);
    }
    order.into_iter().map(|key| groups.remove(&key).unwrap_or_default()).collect()
}

impl Dispatch<'_> {
    /// Stops every chunk of `arm`: running ones finish their current item, queued ones run
    /// none.
    fn cancel_arm(&mut self, arm: usize) {
        for c in self.chunks.iter().filter(|c| c.live && c.items.first().is_some_and(|it| it.arm == arm)) {
            c.cancel.store(true, Ordering::Release);
        }
    }

    /// The record of an item its arm's breaker skipped.
    fn not_run(&self, item: WorkItem, note: &str) -> Finished {
        Finished { item, output: self.ctx.failed(item, note) }
    }

    /// Hands a chunk to the executor: one job running its items in order, streaming each
    /// result back, until the chunk is cancelled.
    fn submit(&mut self, items: Vec<WorkItem>) {
        let id = self.chunks.len();
        let chunk = Chunk { items, received: 0, cancel: Arc::new(AtomicBool::new(false)), live: true };
        let (c, tx_items, tx_end, cancel) = (self.ctx.clone(), self.tx.clone(), self.tx.clone(), chunk.cancel.clone());
        let items = chunk.items.clone();
        self.executor.submit(
            move || {
                for it in items {
                    if cancel.load(Ordering::Acquire) {
                        break;
                    }
                    let out = c.run(it);
                    if tx_items.send(Msg::Item(id, it, out)).is_err() {
                        break;
                    }
                }
            },
            move |r: Result<(), vlnbound_plugin_host::HostError>| {
                let _ = tx_end.send(Msg::Ended(id, r.err().map(|e| e.to_string())));
            },
        );
        self.chunks.push(chunk);
        self.live += 1;
    }

    /// Takes one message: a result of a live chunk is `finished`; a chunk that failed records
    /// the item it was on as failed and leaves the items after it to `resubmit`. Messages of a
    /// chunk that ended are ignored.
    fn receive(&mut self, msg: Msg, finished: &mut Vec<Finished>, resubmit: &mut Vec<Vec<WorkItem>>) {
        match msg {
            Msg::Item(id, item, output) => {
                let c = &mut self.chunks[id];
                if c.live {
                    c.received += 1;
                    finished.push(Finished { item, output });
                }
            }
            Msg::Ended(id, err) => {
                let c = &mut self.chunks[id];
                if !c.live {
                    return;
                }
                c.live = false;
                self.live -= 1;
                // A chunk of a stopped arm: what it did not run is recorded as not run.
                if let Some(note) = c.items.first().and_then(|it| self.breaker.stopped[it.arm].clone()) {
                    let unrun = c.items[c.received.min(c.items.len())..].to_vec();
                    finished.extend(unrun.into_iter().map(|item| self.not_run(item, &note)));
                    return;
                }
                let Some(reason) = err else { return };
                c.cancel.store(true, Ordering::Release);
                let (failed, rest) =
                    (c.items.get(c.received).copied(), c.items[(c.received + 1).min(c.items.len())..].to_vec());
                if let Some(item) = failed {
                    finished.push(Finished { item, output: self.ctx.failed(item, &reason) });
                }
                if !rest.is_empty() {
                    resubmit.push(rest);
                }
            }
        }
    }
}
