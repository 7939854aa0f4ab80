//! What furnishes each kind of room, and how it stands (the recipes).
//!
//! Sizes come from the measured table (`sizes`); heights of wall-mounted items are typical
//! mounting heights of the box centre.

use crate::SynthError;
use crate::furnish::{Placer, WallOpts};
use crate::layout::RoomKind;

const CORNER: WallOpts = WallOpts { perpendicular: false, z_center: None, side: None, u: None, corner: true };
const WALL: WallOpts = WallOpts { perpendicular: false, z_center: None, side: None, u: None, corner: false };
const HEAD_TO_WALL: WallOpts = WallOpts { perpendicular: true, z_center: None, side: None, u: None, corner: false };

/// Furnishes the placer's room as a `kind`.
pub(crate) fn furnish(p: &mut Placer<'_>, kind: RoomKind) -> Result<(), SynthError> {
    match kind {
        RoomKind::Bedroom => bedroom(p),
        RoomKind::Bathroom => bathroom(p),
        RoomKind::Kitchen => kitchen(p),
        RoomKind::LivingRoom => living_room(p),
        RoomKind::DiningRoom => dining_room(p),
        RoomKind::Hallway => hallway(p),
        RoomKind::Office => office(p),
        RoomKind::StairsLanding => stairs_landing(p),
    }
}

fn bedroom(p: &mut Placer<'_>) -> Result<(), SynthError> {
    // A double bed, or a single one (half as wide, a little shorter) in a small room.
    let bed = match p.wall("bed", 1.0, HEAD_TO_WALL)? {
        Some(b) => Some(b),
        None => p.wall_scaled("bed", HEAD_TO_WALL, 0.88, 0.5)?,
    };
    if let Some(bed) = bed {
        p.mounted("picture", 1.6, Some(bed), 0.6)?;
        let left = p.beside(bed, "nightstand", -1.0, 0.85)?;
        let right = p.beside(bed, "nightstand", 1.0, 0.6)?;
        if let Some(n) = left {
            p.on_top(n, "lamp", false, 0.6)?;
        }
        if let Some(n) = right {
            p.on_top(n, "lamp", false, 0.3)?;
        }
    }
    p.wall("wardrobe", 0.7, WALL)?;
    if let Some(d) = p.wall("dresser", 0.5, WALL)? {
        p.mounted("mirror", 1.45, Some(d), 0.4)?;
    }
    p.wall("plant", 0.3, CORNER)?;
    p.wall("chair", 0.3, CORNER)?;
    p.mounted("picture", 1.5, None, 0.4)?;
    Ok(())
}

fn bathroom(p: &mut Placer<'_>) -> Result<(), SynthError> {
    p.wall("toilet", 1.0, HEAD_TO_WALL)?;
    if let Some(v) = p.wall("vanity", 1.0, WALL)? {
        p.on_top(v, "sink", false, 1.0)?;
        p.mounted("mirror", 1.55, Some(v), 0.8)?;
    }
    p.wall("bathtub", 0.7, CORNER)?;
    p.mounted("towel", 1.2, None, 0.7)?;
    p.wall("trashcan", 0.4, CORNER)?;
    Ok(())
}

fn kitchen(p: &mut Placer<'_>) -> Result<(), SynthError> {
    if let Some(c) = p.wall("kitchen counter", 1.0, WALL)? {
        p.on_top(c, "microwave", true, 0.6)?;
        p.mounted("kitchen cabinet", 1.85, Some(c), 0.7)?;
        let dir = if p.rng_chance(0.5) { 1.0 } else { -1.0 };
        if p.beside(c, "refrigerator", dir, 0.9)?.is_none() {
            p.wall("refrigerator", 1.0, WALL)?;
        }
        p.beside(c, "stove", -dir, 0.6)?;
    } else {
        p.wall("refrigerator", 1.0, WALL)?;
        p.wall("stove", 0.7, WALL)?;
    }
    if let Some(island) = p.center("kitchen island", (1.2, 0.6), 0.9, 0.45)? {
        p.facing(island, "stool", 0.1, true, 0.7)?;
    } else if p.room_area_m2() >= 16.0 {
        // An eat-in kitchen.
        if let Some(table) = p.center("dining table", (0.8, 0.75), 0.8, 0.8)? {
            p.around(table, "dining chair", 0.0)?;
        }
    }
    p.wall("trashcan", 0.5, CORNER)?;
    Ok(())
}

fn living_room(p: &mut Placer<'_>) -> Result<(), SynthError> {
    if let Some(sofa) = p.wall("couch", 1.0, WALL)? {
        p.mounted("picture", 1.6, Some(sofa), 0.6)?;
        p.facing(sofa, "coffee table", 0.45, false, 0.85)?;
        if let Some(stand) = p.opposite(sofa, "tv stand", 0.7)? {
            p.on_top(stand, "tv", true, 0.9)?;
        }
        let dir = if p.rng_chance(0.5) { 1.0 } else { -1.0 };
        p.beside(sofa, "plant", dir, 0.4)?;
    }
    p.wall("sofa chair", 0.6, WALL)?;
    p.wall("bookshelf", 0.4, WALL)?;
    p.wall("plant", 0.5, CORNER)?;
    p.mounted("picture", 1.5, None, 0.5)?;
    Ok(())
}

fn dining_room(p: &mut Placer<'_>) -> Result<(), SynthError> {
    if let Some(table) = p.center("dining table", (0.8, 0.75), 0.8, 1.0)? {
        p.around(table, "dining chair", 0.4)?;
    }
    p.wall("cabinet", 0.6, WALL)?;
    p.mounted("picture", 1.5, None, 0.7)?;
    p.wall("plant", 0.4, CORNER)?;
    Ok(())
}

fn hallway(p: &mut Placer<'_>) -> Result<(), SynthError> {
    p.mounted("picture", 1.5, None, 0.8)?;
    p.mounted("picture", 1.5, None, 0.4)?;
    p.wall("coat rack", 0.3, CORNER)?;
    p.wall("plant", 0.3, CORNER)?;
    p.wall("bench", 0.25, WALL)?;
    Ok(())
}

fn office(p: &mut Placer<'_>) -> Result<(), SynthError> {
    if let Some(desk) = p.wall("desk", 1.0, WALL)? {
        p.on_top(desk, "monitor", true, 0.9)?;
        p.facing(desk, "office chair", 0.05, true, 0.9)?;
    }
    p.wall("bookshelf", 0.8, WALL)?;
    p.wall("file cabinet", 0.6, WALL)?;
    p.wall("plant", 0.4, CORNER)?;
    p.mounted("picture", 1.5, None, 0.5)?;
    Ok(())
}

fn stairs_landing(p: &mut Placer<'_>) -> Result<(), SynthError> {
    if let Some(stair) = p.wall("stair", 1.0, WALL)? {
        p.facing(stair, "railing", 0.0, false, 0.8)?;
    }
    p.wall("plant", 0.4, CORNER)?;
    p.mounted("picture", 1.5, None, 0.6)?;
    p.wall("bench", 0.2, WALL)?;
    Ok(())
}
