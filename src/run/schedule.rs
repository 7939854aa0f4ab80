//! Dispatch of work items in chunks of one scan and one arm.
//!
//! A chunk runs its items in order on one worker, so each plugin instance sees each viewpoint
//! of the scan for the first time once (first visits are what cost at the plugin boundary),
//! and results stream back item by item. When a chunk fails (a plugin call timed out or the
//! job panicked), the item it was on is recorded as failed and the items after it go out as a
//! new chunk; the old job is cancelled and anything it still sends is ignored.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, mpsc};

use vlnbound_plugin_host::Executor;

use super::ExperimentEpisodes;
use super::job::{JobContext, JobOutput, WorkItem};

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
    let mut dispatch = Dispatch { executor, ctx, tx, chunks: Vec::new(), live: 0 };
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
        for chunk in resubmit {
            dispatch.submit(chunk);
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
