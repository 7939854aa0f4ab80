//! The host's mirror of a perception plugin's input cache (see the SDK's `ObserveRequest`).
//!
//! The ideal objects of a viewpoint repeat on every visit, and so do its sensor frames (a turn
//! is rendered once per viewpoint and sensor configuration): both are sent once (`Store`) and
//! afterwards only what changes (`Cached`). Ideal-only viewpoints use slots `0..MAX_SLOTS`,
//! which start over when all are used. Viewpoints with frames (megabytes each) use a small
//! pool of `frame_slots` slots above those, reused least recently used first; a `Store` into a
//! reused slot replaces the plugin's copy, so both sides hold at most `frame_slots` turns.

use std::collections::{BTreeMap, VecDeque};

use vlnbound_core::{Frames, PerceptionInput, SceneObject};

/// Ideal-only cache slots per instance (about 4 KB per side for 10 objects).
pub(crate) const MAX_SLOTS: u32 = 1024;

/// Turns kept per instance by default (at 40 frames of 160x120, about 5.4 MB each per side).
pub const DEFAULT_FRAME_SLOTS: u32 = 16;

/// What a slot holds on the plugin's side, as far as the host needs to know.
struct Stored {
    ideal: Vec<SceneObject>,
    frames: Frames,
}

/// Which slot holds which viewpoint (keyed by scan too: episodes of different scans may
/// alternate on one instance), and what was stored there.
pub(crate) struct InputCache {
    slot_of: BTreeMap<String, BTreeMap<String, u32>>,
    stored: BTreeMap<u32, Stored>,
    next_ideal_slot: u32,
    frame_slots: u32,
    /// Frame slots in use with their viewpoint, least recently used first.
    frame_lru: VecDeque<(u32, String, String)>,
}

/// How to send one input.
pub(crate) enum Plan {
    /// The plugin's slot holds this viewpoint; `frames_kept` when its frames are these too
    /// (otherwise they are sent and replace the slot's).
    Cached { slot: u32, frames_kept: bool },
    /// Send the whole input into `slot`.
    Store { slot: u32 },
    /// Send the whole input and keep nothing (frames with no frame slots configured).
    Full,
}

impl InputCache {
    /// A cache keeping at most `frame_slots` turns of frames (0: frames are never kept).
    pub(crate) fn new(frame_slots: u32) -> Self {
        Self {
            slot_of: BTreeMap::new(),
            stored: BTreeMap::new(),
            next_ideal_slot: 0,
            frame_slots,
            frame_lru: VecDeque::new(),
        }
    }

    /// How to send `input`.
    pub(crate) fn plan(&mut self, input: &PerceptionInput) -> Plan {
        let slot = self.slot_of.get(&input.scan).and_then(|m| m.get(&input.viewpoint)).copied();
        if let Some(slot) = slot {
            if let Some(s) = self.stored.get(&slot)
                && s.ideal == input.ideal
            {
                // Identity first: a revisit of a cached turn is a pointer comparison.
                let frames_kept = s.frames.same_as(&input.frames) || s.frames == input.frames;
                if frames_kept || input.frames.is_empty() == s.frames.is_empty() {
                    self.touch(slot);
                    return Plan::Cached { slot, frames_kept };
                }
            }
            self.forget_slot(slot);
        }
        if !input.frames.is_empty() && self.frame_slots == 0 {
            return Plan::Full;
        }
        Plan::Store { slot: self.fresh_slot(!input.frames.is_empty()) }
    }

    /// Notes that the plugin now holds `input` in `slot` (after a successful `Store`).
    pub(crate) fn stored(&mut self, slot: u32, input: &PerceptionInput) {
        self.stored.insert(slot, Stored { ideal: input.ideal.clone(), frames: input.frames.clone() });
        self.slot_of.entry(input.scan.clone()).or_default().insert(input.viewpoint.clone(), slot);
        if slot >= MAX_SLOTS {
            self.frame_lru.retain(|(s, _, _)| *s != slot);
            self.frame_lru.push_back((slot, input.scan.clone(), input.viewpoint.clone()));
        }
    }

    /// Notes new frames sent with a `Cached` request (the plugin replaced the slot's frames).
    pub(crate) fn replaced_frames(&mut self, slot: u32, frames: &Frames) {
        if let Some(s) = self.stored.get_mut(&slot) {
            s.frames = frames.clone();
        }
    }

    /// Forgets the viewpoint of `input` (after a failed call: whether the plugin kept the
    /// input is unknown, so it is sent whole next time).
    pub(crate) fn forget(&mut self, input: &PerceptionInput) {
        if let Some(slot) = self.slot_of.get(&input.scan).and_then(|m| m.get(&input.viewpoint)).copied() {
            self.forget_slot(slot);
        }
    }

    fn forget_slot(&mut self, slot: u32) {
        self.stored.remove(&slot);
        for m in self.slot_of.values_mut() {
            m.retain(|_, s| *s != slot);
        }
        self.frame_lru.retain(|(s, _, _)| *s != slot);
    }

    fn touch(&mut self, slot: u32) {
        if let Some(i) = self.frame_lru.iter().position(|(s, _, _)| *s == slot)
            && let Some(entry) = self.frame_lru.remove(i)
        {
            self.frame_lru.push_back(entry);
        }
    }

    /// A slot for a new viewpoint: with frames, a free frame slot or the least recently used
    /// one (its viewpoint is forgotten); without, the next ideal slot, starting over when every
    /// one is used (every later `Store` overwrites the plugin's copy).
    fn fresh_slot(&mut self, with_frames: bool) -> u32 {
        if with_frames {
            let in_use = self.frame_lru.len() as u32;
            if in_use < self.frame_slots {
                return (MAX_SLOTS..MAX_SLOTS + self.frame_slots)
                    .find(|s| !self.stored.contains_key(s))
                    .unwrap_or(MAX_SLOTS + in_use);
            }
            if let Some((slot, _, _)) = self.frame_lru.front().cloned() {
                self.forget_slot(slot);
                return slot;
            }
        }
        if self.next_ideal_slot >= MAX_SLOTS {
            let ideal: Vec<u32> = self.stored.keys().copied().filter(|s| *s < MAX_SLOTS).collect();
            for s in ideal {
                self.forget_slot(s);
            }
            self.next_ideal_slot = 0;
        }
        let slot = self.next_ideal_slot;
        self.next_ideal_slot += 1;
        slot
    }

    /// Bytes of frame pixels the plugin holds for this instance (as the host counts them).
    pub(crate) fn frame_bytes(&self) -> usize {
        self.stored.values().map(|s| s.frames.pixel_bytes()).sum()
    }
}
