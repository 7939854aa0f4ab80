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

use super::World;
use super::job::{JobContext, JobOutput, WorkItem};

/// The longest a finished result waits before it is committed to the journal.
const COMMIT_INTERVAL: std::time::Duration = std::time::Duration::from_millis(3);

/// What the scheduler hands to the runner.
pub(crate) enum Event {
    /// An item finished (possibly as a failed episode).
    Done(WorkItem, JobOutput),
}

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

/// Runs `items` on `executor`; `on_batch` receives the events that arrived together (a group
/// of results to commit at once) and may fail, which stops the run.
pub(crate) fn run_chunked<E>(
    executor: &Executor,
    ctx: &Arc<JobContext>,
    world: &World,
    items: Vec<WorkItem>,
    mut on_batch: impl FnMut(Vec<Event>) -> Result<(), E>,
) -> Result<(), E> {
    // Chunks keep the work order of `items` (episode-major) at the granularity of (scan, arm).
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
    let (tx, rx) = mpsc::channel::<Msg>();
    let mut chunks: Vec<Chunk> = Vec::new();
    let mut live = 0usize;
    let submit = |id: usize, chunk: &Chunk| {
        let (c, tx_items, tx_end, cancel) = (ctx.clone(), tx.clone(), tx.clone(), chunk.cancel.clone());
        let items = chunk.items.clone();
        executor.submit(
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
    };
    for key in order {
        let items = groups.remove(&key).unwrap_or_default();
        let chunk = Chunk { items, received: 0, cancel: Arc::new(AtomicBool::new(false)), live: true };
        submit(chunks.len(), &chunk);
        chunks.push(chunk);
        live += 1;
    }
    let mut pending = Vec::new();
    while live > 0 {
        let Ok(first) = rx.recv() else { break };
        let mut msgs = vec![first];
        while msgs.len() < 4096 {
            match rx.try_recv() {
                Ok(m) => msgs.push(m),
                Err(_) => break,
            }
        }
        let mut events = Vec::with_capacity(msgs.len());
        for m in msgs {
            match m {
                Msg::Item(id, it, out) => {
                    let c = &mut chunks[id];
                    if c.live {
                        c.received += 1;
                        events.push(Event::Done(it, out));
                    }
                }
                Msg::Ended(id, err) => {
                    let c = &mut chunks[id];
                    if !c.live {
                        continue;
                    }
                    c.live = false;
                    live -= 1;
                    let Some(reason) = err else { continue };
                    c.cancel.store(true, Ordering::Release);
                    let (failed, rest) =
                        (c.items.get(c.received).copied(), c.items[(c.received + 1).min(c.items.len())..].to_vec());
                    if let Some(it) = failed {
                        events.push(Event::Done(it, ctx.failed(it, &reason)));
                    }
                    if !rest.is_empty() {
                        pending.push(Chunk {
                            items: rest,
                            received: 0,
                            cancel: Arc::new(AtomicBool::new(false)),
                            live: true,
                        });
                    }
                }
            }
        }
        for chunk in pending.drain(..) {
            submit(chunks.len(), &chunk);
            chunks.push(chunk);
            live += 1;
        }
        on_batch(events)?;
        // Let results pile up for a moment: senders do not wake a receiver that is not
        // waiting, so this turns one wake-up and two writes per episode into a few per batch.
        std::thread::sleep(COMMIT_INTERVAL);
    }
    Ok(())
}
