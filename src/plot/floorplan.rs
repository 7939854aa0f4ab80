//! A top-down floor plan of a synthetic house: rooms, walls, doors with their swing, labelled
//! objects, the navigation graph and, optionally, one episode's path and instruction.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use vlnbound_core::OrientedBox;
use vlnbound_synth::{House, RoomKind, SynthPath};

use super::{DrawResult, Figure, de, palette, text_style, wrap};

/// Pixels per metre.
const SCALE: f64 = 64.0;
/// Margin around the plan, pixels.
const MARGIN: f64 = 36.0;
/// Height of the title band, pixels.
const TITLE_H: f64 = 40.0;
/// Height of one caption line, pixels.
const LINE_H: f64 = 22.0;

/// The floor plan of `house`, with one instruction of `path` when given.
pub struct FloorPlan<'a> {
    house: &'a House,
    episode: Option<(&'a SynthPath, usize)>,
    bounds: (f64, f64, f64, f64),
    caption: Vec<String>,
}

impl<'a> FloorPlan<'a> {
    /// The plan of `house`; `episode` is a path of the house and the index of one of its
    /// instructions.
    pub fn new(house: &'a House, episode: Option<(&'a SynthPath, usize)>) -> Self {
        let geo = house.geometry();
        let mut b = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        for w in &geo.walls {
            let a = w.aabb();
            b = (b.0.min(a.min.x), b.1.min(a.min.y), b.2.max(a.max.x), b.3.max(a.max.y));
        }
        let width_px = (b.2 - b.0) * SCALE + 2.0 * MARGIN;
        let chars = ((width_px - 2.0 * MARGIN) / 7.6).max(40.0) as usize;
        let caption = match episode {
            Some((p, k)) => {
                let mut lines = vec![format!(
                    "Episode {}_{k} ({}, {:.1} m, {} viewpoints):",
                    p.path_id,
                    p.split,
                    p.distance_m,
                    p.path.len()
                )];
                lines.extend(wrap(&format!("\u{201c}{}\u{201d}", p.instructions[k]), chars));
                lines
            }
            None => Vec::new(),
        };
        Self { house, episode, bounds: b, caption }
    }

    fn px(&self, x: f64, y: f64) -> (i32, i32) {
        let (x0, _, _, y1) = self.bounds;
        ((MARGIN + (x - x0) * SCALE).round() as i32, (TITLE_H + MARGIN + (y1 - y) * SCALE).round() as i32)
    }

    fn footprint(&self, b: &OrientedBox) -> Vec<(i32, i32)> {
        let c = b.corners();
        // Corners 0, 1, 3, 2 go round the bottom face.
        [0usize, 1, 3, 2].iter().map(|&k| self.px(c[k].x, c[k].y)).collect()
    }
}

fn room_fill(kind: RoomKind) -> RGBColor {
    match kind {
        RoomKind::Bedroom => RGBColor(226, 234, 250),
        RoomKind::Bathroom => RGBColor(214, 242, 244),
        RoomKind::Kitchen => RGBColor(252, 238, 212),
        RoomKind::LivingRoom => RGBColor(232, 246, 222),
        RoomKind::DiningRoom => RGBColor(250, 230, 230),
        RoomKind::Hallway => RGBColor(238, 238, 238),
        RoomKind::Office => RGBColor(240, 232, 250),
        RoomKind::StairsLanding => RGBColor(244, 238, 226),
    }
}

/// A stable colour per category (FNV-1a of the name into the palette).
fn category_color(category: &str) -> RGBColor {
    let h = vlnbound_core::hash::fnv1a(category.as_bytes());
    palette((h % 10) as usize)
}

/// Pixel boxes of the labels drawn so far, to keep new labels off them.
#[derive(Default)]
struct Labels(Vec<(i32, i32, i32, i32)>);

impl Labels {
    /// The box of `text` at `px` pixels anchored at (x, y): centred or top-left.
    fn rect(x: i32, y: i32, text: &str, px: f64, centred: bool) -> (i32, i32, i32, i32) {
        let w = (text.chars().count() as f64 * px * 0.56).ceil() as i32;
        let h = px.ceil() as i32;
        if centred { (x - w / 2, y - h / 2, x + w / 2, y + h / 2) } else { (x, y, x + w, y + h) }
    }

    fn free(&self, x: i32, y: i32, text: &str, px: f64, centred: bool) -> bool {
        let (a0, b0, a1, b1) = Self::rect(x, y, text, px, centred);
        self.0.iter().all(|&(c0, d0, c1, d1)| a1 <= c0 || c1 <= a0 || b1 <= d0 || d1 <= b0)
    }

    fn take(&mut self, x: i32, y: i32, text: &str, px: f64, centred: bool) {
        self.0.push(Self::rect(x, y, text, px, centred));
    }
}

const INK: RGBColor = RGBColor(40, 40, 40);
const WALL: RGBColor = RGBColor(55, 55, 60);
const DOOR: RGBColor = RGBColor(150, 90, 40);
const NODE: RGBColor = RGBColor(60, 90, 160);
const EDGE: RGBColor = RGBColor(150, 165, 200);
const PATH: RGBColor = RGBColor(235, 110, 0);

impl Figure for FloorPlan<'_> {
    fn size(&self) -> (u32, u32) {
        let (x0, y0, x1, y1) = self.bounds;
        let w = (x1 - x0) * SCALE + 2.0 * MARGIN;
        let h = TITLE_H + (y1 - y0) * SCALE + 2.0 * MARGIN + LINE_H * (self.caption.len() as f64 + 1.5);
        (w.max(760.0).round() as u32, h.round() as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        root.fill(&WHITE).map_err(de)?;
        let h = self.house;
        let geo = h.geometry();
        let objs = h.objects().objects();

        for r in &geo.rooms {
            let (a, b) = (self.px(r.min_xy.x, r.max_xy.y), self.px(r.max_xy.x, r.min_xy.y));
            root.draw(&Rectangle::new([a, b], room_fill(r.kind).filled())).map_err(de)?;
        }
        // Objects, lowest first so stacked items are drawn over their support.
        let mut order: Vec<usize> = (0..objs.len()).filter(|&i| objs[i].category != "door").collect();
        order.sort_by(|&a, &b| objs[a].bbox.aabb().min.z.total_cmp(&objs[b].bbox.aabb().min.z).then(a.cmp(&b)));
        for &i in &order {
            let o = &objs[i];
            let c = category_color(&o.category);
            let poly = self.footprint(&o.bbox);
            root.draw(&Polygon::new(poly.clone(), c.mix(0.28).filled())).map_err(de)?;
            let mut outline = poly;
            outline.push(outline[0]);
            root.draw(&PathElement::new(outline, c.stroke_width(2))).map_err(de)?;
        }
        for w in &geo.walls {
            root.draw(&Polygon::new(self.footprint(w), WALL.filled())).map_err(de)?;
        }
        for d in &geo.doors {
            // Hinge at one jamb; the leaf stands open into rooms[0] (a bedroom rather than the
            // hallway); the arc shows its swing.
            let t = nalgebra::Vector2::new(-d.normal_xy.y, d.normal_xy.x);
            let n = -d.normal_xy;
            let hinge = d.center_xy - t * (d.width_m / 2.0);
            let leaf_end = hinge + n * d.width_m;
            let arc: Vec<(i32, i32)> = (0..=16)
                .map(|k| {
                    let a = k as f64 / 16.0 * std::f64::consts::FRAC_PI_2;
                    let p = hinge + (n * a.cos() + t * a.sin()) * d.width_m;
                    self.px(p.x, p.y)
                })
                .collect();
            root.draw(&PathElement::new(arc, DOOR.stroke_width(1))).map_err(de)?;
            root.draw(&PathElement::new(
                vec![self.px(hinge.x, hinge.y), self.px(leaf_end.x, leaf_end.y)],
                DOOR.stroke_width(3),
            ))
            .map_err(de)?;
        }
        let g = h.graph();
        for a in 0..g.len() as u32 {
            for &(b, _) in g.neighbors(a) {
                if b > a {
                    let (pa, pb) = (g.position(a), g.position(b));
                    root.draw(&PathElement::new(vec![self.px(pa.x, pa.y), self.px(pb.x, pb.y)], EDGE.stroke_width(1)))
                        .map_err(de)?;
                }
            }
        }
        for a in 0..g.len() as u32 {
            let p = g.position(a);
            root.draw(&Circle::new(self.px(p.x, p.y), 4, NODE.filled())).map_err(de)?;
        }
        if let Some((path, _)) = self.episode {
            self.draw_path(root, path)?;
        }
        self.draw_labels(root)?;
        self.draw_frame(root)
    }
}

impl FloorPlan<'_> {
    fn draw_path<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, path: &SynthPath) -> DrawResult {
        let g = self.house.graph();
        let pts: Vec<nalgebra::Point3<f64>> =
            path.path.iter().filter_map(|id| g.index_of(id)).map(|i| g.position(i)).collect();
        let px: Vec<(i32, i32)> = pts.iter().map(|p| self.px(p.x, p.y)).collect();
        root.draw(&PathElement::new(px.clone(), PATH.stroke_width(5))).map_err(de)?;
        // An arrow head at the middle of every step.
        for w in pts.windows(2) {
            let d = (w[1] - w[0]).xy().normalize();
            let n = nalgebra::Vector2::new(-d.y, d.x);
            let m = nalgebra::Point2::new((w[0].x + w[1].x) / 2.0, (w[0].y + w[1].y) / 2.0);
            let tip = m + d * 0.22;
            let (l, r) = (m - d * 0.08 + n * 0.14, m - d * 0.08 - n * 0.14);
            let tri = vec![self.px(tip.x, tip.y), self.px(l.x, l.y), self.px(r.x, r.y)];
            root.draw(&Polygon::new(tri, PATH.filled())).map_err(de)?;
        }
        if let (Some(s), Some(e)) = (pts.first(), pts.last()) {
            // The start heading (clockwise from +y) as a short ray.
            let (hx, hy) = (path.heading_rad.sin(), path.heading_rad.cos());
            let tip = self.px(s.x + hx * 0.6, s.y + hy * 0.6);
            root.draw(&PathElement::new(vec![self.px(s.x, s.y), tip], RGBColor(30, 140, 60).stroke_width(3)))
                .map_err(de)?;
            root.draw(&Circle::new(self.px(s.x, s.y), 9, RGBColor(30, 140, 60).filled())).map_err(de)?;
            root.draw(&Circle::new(self.px(e.x, e.y), 9, RGBColor(200, 30, 30).filled())).map_err(de)?;
            let label = |p: &nalgebra::Point3<f64>, s: &str, c: RGBColor| {
                let (x, y) = self.px(p.x, p.y);
                Text::new(s.to_string(), (x + 12, y - 12), text_style(15.0, c))
            };
            root.draw(&label(s, "start", RGBColor(20, 110, 45))).map_err(de)?;
            root.draw(&label(e, "goal", RGBColor(170, 20, 20))).map_err(de)?;
        }
        Ok(())
    }

    fn draw_labels<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let geo = self.house.geometry();
        let objs = self.house.objects().objects();
        let mut placed = Labels::default();
        for r in &geo.rooms {
            let (x, y) = self.px(r.min_xy.x, r.max_xy.y);
            let name = r.kind.name().to_uppercase();
            placed.take(x + 6, y + 5, &name, 15.0, false);
            root.draw(&Text::new(name, (x + 6, y + 5), text_style(15.0, RGBColor(90, 90, 100)))).map_err(de)?;
        }
        let centred = |px: f64, c: RGBColor| text_style(px, c).pos(Pos::new(HPos::Center, VPos::Center));
        // Floor items first (they are the bigger ones), then what stands on or hangs above them.
        let mut order: Vec<usize> = (0..objs.len()).filter(|&i| objs[i].category != "door").collect();
        order.sort_by(|&a, &b| objs[a].bbox.aabb().min.z.total_cmp(&objs[b].bbox.aabb().min.z).then(a.cmp(&b)));
        for i in order {
            let b = &objs[i].bbox;
            let (mut x, mut y) = self.px(b.center.x, b.center.y);
            if b.aabb().min.z > 0.5 {
                // Wall-mounted: the label goes into the room, in front of the item.
                let n = b.axis(1);
                x += (n.x * 14.0).round() as i32;
                y -= (n.y * 14.0).round() as i32;
            }
            let name = &objs[i].raw_name;
            // The first free spot of: centred, then stepped down and up by a line.
            let spot = [0, 13, -13, 26, -26]
                .into_iter()
                .map(|dy| (x, y + dy))
                .find(|&(x, y)| placed.free(x, y, name, 11.5, true));
            let (x, y) = spot.unwrap_or((x, y));
            placed.take(x, y, name, 11.5, true);
            root.draw(&Text::new(name.clone(), (x, y), centred(11.5, INK))).map_err(de)?;
        }
        Ok(())
    }

    fn draw_frame<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let h = self.house;
        let split = if h.is_unseen() { "val_unseen" } else { "train / val_seen" };
        let title = format!(
            "{} ({split}): {} rooms, {} viewpoints, {} edges, {} objects, {} paths",
            h.scan(),
            h.geometry().rooms.len(),
            h.graph().len(),
            h.graph().edge_count(),
            h.objects().objects().len(),
            h.paths().len()
        );
        root.draw(&Text::new(title, (MARGIN as i32, 12), text_style(17.0, INK))).map_err(de)?;
        let (_, y0, _, y1) = self.bounds;
        let mut y = (TITLE_H + 2.0 * MARGIN + (y1 - y0) * SCALE) as i32;
        // Scale bar: 1 m and 2 m.
        let x = MARGIN as i32;
        let m = SCALE as i32;
        root.draw(&Rectangle::new([(x, y - 6), (x + m, y)], INK.filled())).map_err(de)?;
        root.draw(&Rectangle::new([(x + m, y - 6), (x + 2 * m, y)], INK.stroke_width(1))).map_err(de)?;
        root.draw(&Text::new("0", (x - 3, y + 3), text_style(11.0, INK))).map_err(de)?;
        root.draw(&Text::new("1", (x + m - 3, y + 3), text_style(11.0, INK))).map_err(de)?;
        root.draw(&Text::new("2 m", (x + 2 * m - 3, y + 3), text_style(11.0, INK))).map_err(de)?;
        let lx = x + 2 * m + 50;
        root.draw(&Circle::new((lx, y - 3), 4, NODE.filled())).map_err(de)?;
        root.draw(&PathElement::new(vec![(lx + 8, y - 3), (lx + 30, y - 3)], EDGE.stroke_width(1))).map_err(de)?;
        root.draw(&Text::new("viewpoints and edges", (lx + 36, y - 10), text_style(13.0, INK))).map_err(de)?;
        if self.episode.is_some() {
            let lx = lx + 190;
            root.draw(&PathElement::new(vec![(lx, y - 3), (lx + 30, y - 3)], PATH.stroke_width(5))).map_err(de)?;
            root.draw(&Text::new("reference path", (lx + 38, y - 10), text_style(13.0, INK))).map_err(de)?;
        }
        y += LINE_H as i32;
        for line in &self.caption {
            root.draw(&Text::new(line.clone(), (x, y), text_style(14.5, INK))).map_err(de)?;
            y += LINE_H as i32;
        }
        Ok(())
    }
}
