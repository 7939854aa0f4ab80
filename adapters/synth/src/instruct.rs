//! R2R-style instructions from a small grammar: three phrasings of one path, naming the rooms
//! left and entered, doors, turns, landmarks passed and the landmark to stop at.

use nalgebra::{Point2, Vector2};

use crate::layout::RoomKind;
use crate::rng::{SynthRng, chance, index, pick};

/// What an instruction can say about one viewpoint of a path.
#[derive(Debug, Clone)]
pub(crate) struct NodeFacts<'a> {
    pub xy: Point2<f64>,
    pub room: RoomKind,
    /// The edge from this node to the next passes a door.
    pub door_after: bool,
    /// A landmark close to this node (raw name), if any.
    pub landmark: Option<&'a str>,
}

/// What an instruction can say about a path.
#[derive(Debug, Clone)]
pub(crate) struct PathFacts<'a> {
    pub nodes: Vec<NodeFacts<'a>>,
    /// Start heading (Matterport convention: clockwise from +y).
    pub heading_rad: f64,
    /// The landmark at the goal.
    pub stop: &'a str,
    /// The goal lies in front of the stop landmark's front face.
    pub stop_in_front: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Turn {
    Straight,
    Left,
    Right,
    Around,
}

/// The turn from direction `a` to direction `b`, seen from above with z up (a positive
/// counter-clockwise angle is a left turn).
pub(crate) fn turn(a: &Vector2<f64>, b: &Vector2<f64>) -> Turn {
    let cross = a.x * b.y - a.y * b.x;
    let angle = cross.atan2(a.dot(b)).to_degrees();
    if angle.abs() > 145.0 {
        Turn::Around
    } else if angle > 60.0 {
        Turn::Left
    } else if angle < -60.0 {
        Turn::Right
    } else {
        Turn::Straight
    }
}

#[derive(Debug, Clone)]
enum Clause<'a> {
    Turn(Turn),
    Exit(RoomKind),
    Enter(RoomKind),
    Door,
    Pass(&'a str),
    Straight,
    Stop(&'a str),
}

fn room_name(rng: &mut SynthRng, k: RoomKind) -> &'static str {
    let names: &[&'static str] = match k {
        RoomKind::Hallway => &["hallway", "hall", "corridor"],
        RoomKind::LivingRoom => &["living room", "lounge"],
        RoomKind::StairsLanding => &["landing", "stairs landing"],
        RoomKind::Office => &["office", "study"],
        other => return other.name(),
    };
    names[index(rng, names.len())]
}

fn say(rng: &mut SynthRng, c: &Clause<'_>, stop_in_front: bool) -> String {
    match *c {
        Clause::Turn(Turn::Left) => pick(rng, &["turn left", "make a left", "take a left"]).to_string(),
        Clause::Turn(Turn::Right) => pick(rng, &["turn right", "make a right", "take a right"]).to_string(),
        Clause::Turn(Turn::Around) => pick(rng, &["turn around", "turn back"]).to_string(),
        Clause::Turn(Turn::Straight) | Clause::Straight => {
            pick(rng, &["walk straight", "go straight ahead", "continue forward"]).to_string()
        }
        Clause::Exit(r) => {
            format!("{} the {}", pick(rng, &["walk out of", "exit", "leave", "go out of"]), room_name(rng, r))
        }
        Clause::Enter(r) => {
            format!("{} the {}", pick(rng, &["enter", "go into", "walk into", "head into"]), room_name(rng, r))
        }
        Clause::Door => {
            pick(rng, &["go through the door", "walk through the doorway", "pass through the door"]).to_string()
        }
        Clause::Pass(l) => format!("{} the {l}", pick(rng, &["walk past", "go past", "pass", "continue past"])),
        Clause::Stop(l) => {
            let mut rel = vec!["stop next to", "wait by", "stop near", "stop when you reach", "wait next to"];
            if stop_in_front {
                rel.push("stop in front of");
            }
            format!("{} the {l}", pick(rng, &rel))
        }
    }
}

/// Clauses of the detailed phrasing: every turn, door, room change and landmark, in order.
fn detailed<'a>(f: &PathFacts<'a>) -> Vec<Clause<'a>> {
    let n = f.nodes.len();
    let mut out = Vec::new();
    let first = f.nodes[1].xy - f.nodes[0].xy;
    let facing = Vector2::new(f.heading_rad.sin(), f.heading_rad.cos());
    match turn(&facing, &first) {
        Turn::Straight => {}
        t => out.push(Clause::Turn(t)),
    }
    let mut exited = false;
    for i in 0..n - 1 {
        if f.nodes[i].door_after {
            if !exited && f.nodes[i].room == f.nodes[0].room {
                out.push(Clause::Exit(f.nodes[0].room));
            } else {
                out.push(Clause::Door);
            }
            exited = true;
            if f.nodes[i + 1].room != f.nodes[i].room && i + 1 < n - 1 {
                out.push(Clause::Enter(f.nodes[i + 1].room));
            }
        }
        if i + 1 < n - 1 {
            // Each landmark is named once.
            if let Some(l) =
                f.nodes[i + 1].landmark.filter(|l| !out.iter().any(|c| matches!(c, Clause::Pass(x) if x == l)))
            {
                out.push(Clause::Pass(l));
            }
            let a = f.nodes[i + 1].xy - f.nodes[i].xy;
            let b = f.nodes[i + 2].xy - f.nodes[i + 1].xy;
            match turn(&a, &b) {
                Turn::Straight => {}
                // Two equal turns in a row read as one.
                t if matches!(out.last(), Some(Clause::Turn(u)) if *u == t) => {}
                t => out.push(Clause::Turn(t)),
            }
        }
    }
    let goal = &f.nodes[n - 1];
    if goal.room != f.nodes[n - 2].room
        || (goal.room != f.nodes[0].room && !out.iter().any(|c| matches!(c, Clause::Enter(r) if *r == goal.room)))
    {
        out.push(Clause::Enter(goal.room));
    }
    out.push(Clause::Stop(f.stop));
    out
}

/// Clauses of the landmark phrasing: no room names; doors, turns and landmarks.
fn landmarks_only<'a>(f: &PathFacts<'a>) -> Vec<Clause<'a>> {
    detailed(f)
        .into_iter()
        .map(|c| match c {
            Clause::Exit(_) => Clause::Door,
            other => other,
        })
        .filter(|c| !matches!(c, Clause::Enter(_)))
        .collect()
}

/// Clauses of the concise phrasing: from the start room to the goal room past one landmark
/// (named before leaving when it stands in the start room).
fn concise<'a>(f: &PathFacts<'a>) -> Vec<Clause<'a>> {
    let n = f.nodes.len();
    let start = f.nodes[0].room;
    let passed = f.nodes[1..n - 1].iter().filter_map(|x| x.landmark.filter(|l| *l != f.stop).map(|l| (x.room, l)));
    let mut candidates: Vec<(RoomKind, &'a str)> = passed.collect();
    // Prefer a landmark outside the start room: it says more about the way.
    candidates.sort_by_key(|(room, _)| *room == start);
    let goal = f.nodes[n - 1].room;
    let enter = (goal != start).then_some(Clause::Enter(goal));
    let mut out = Vec::new();
    match candidates.first() {
        Some(&(room, l)) if room == start => {
            out.extend([Clause::Pass(l), Clause::Exit(start)].into_iter().chain(enter))
        }
        Some(&(room, l)) if room == goal => {
            out.extend([Clause::Exit(start)].into_iter().chain(enter).chain([Clause::Pass(l)]))
        }
        Some(&(_, l)) => out.extend([Clause::Exit(start), Clause::Pass(l)].into_iter().chain(enter)),
        None => out.extend([Clause::Exit(start), Clause::Straight].into_iter().chain(enter)),
    }
    out.push(Clause::Stop(f.stop));
    out
}

/// Joins clauses into sentences of one to three clauses.
fn sentences(rng: &mut SynthRng, clauses: &[Clause<'_>], stop_in_front: bool) -> String {
    let mut out = String::new();
    let mut i = 0;
    while i < clauses.len() {
        let take = if clauses.len() - i <= 2 {
            clauses.len() - i
        } else if chance(rng, 0.6) {
            2
        } else {
            1 + usize::from(chance(rng, 0.3)) * 2
        };
        let take = take.min(clauses.len() - i).max(1);
        let parts: Vec<String> = clauses[i..i + take].iter().map(|c| say(rng, c, stop_in_front)).collect();
        let joined = match parts.len() {
            1 => parts[0].clone(),
            2 => format!("{} {} {}", parts[0], pick(rng, &["and", "and then", "then"]), parts[1]),
            _ => format!("{}, {} and {}", parts[0], parts[1..parts.len() - 1].join(", "), parts[parts.len() - 1]),
        };
        let mut chars = joined.chars();
        if let Some(c) = chars.next() {
            if !out.is_empty() {
                out.push(' ');
            }
            out.extend(c.to_uppercase());
            out.push_str(chars.as_str());
            out.push('.');
        }
        i += take;
    }
    out
}

/// Three instructions for a path, or `None` if it has no landmark to pass besides the stop.
pub(crate) fn render(rng: &mut SynthRng, f: &PathFacts<'_>) -> Option<[String; 3]> {
    let n = f.nodes.len();
    if n < 2 || !f.nodes[1..n - 1].iter().any(|x| x.landmark.is_some_and(|l| l != f.stop)) {
        return None;
    }
    let styles = [detailed(f), landmarks_only(f), concise(f)];
    Some(styles.map(|c| sentences(rng, &c, f.stop_in_front)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{Purpose, stream};

    fn node(x: f64, y: f64, room: RoomKind, door_after: bool, landmark: Option<&'static str>) -> NodeFacts<'static> {
        NodeFacts { xy: Point2::new(x, y), room, door_after, landmark }
    }

    #[test]
    fn a_bedroom_to_kitchen_path_reads_like_r2r() {
        // Start facing +y (heading 0), walk +x out of the bedroom, turn left (+y) to the kitchen.
        let f = PathFacts {
            nodes: vec![
                node(0.0, 0.0, RoomKind::Bedroom, true, None),
                node(2.0, 0.0, RoomKind::Hallway, false, Some("picture")),
                node(4.0, 0.0, RoomKind::Hallway, true, Some("plant")),
                node(4.0, 2.0, RoomKind::Kitchen, false, None),
            ],
            heading_rad: 0.0,
            stop: "refrigerator",
            stop_in_front: false,
        };
        let mut rng = stream(1, 0, Purpose::Episodes, 0);
        let [a, b, c] = render(&mut rng, &f).unwrap();
        for s in [&a, &b, &c] {
            assert!(s.contains("refrigerator"), "{s}");
            assert!(s.contains("picture") || s.contains("plant"), "{s}");
            assert!(s.ends_with('.') && s.chars().next().unwrap().is_uppercase(), "{s}");
        }
        assert!(a.contains("right"), "heading 0 then +x is a right turn: {a}");
        assert!(a.contains("left"), "+x then +y is a left turn: {a}");
        assert!(a.contains("bedroom") && a.contains("kitchen"), "{a}");
        assert!(!b.contains("bedroom") && !b.contains("kitchen"), "{b}");
    }

    #[test]
    fn no_landmark_no_instruction() {
        let f = PathFacts {
            nodes: vec![
                node(0.0, 0.0, RoomKind::Bedroom, true, None),
                node(2.0, 0.0, RoomKind::Hallway, false, None),
                node(4.0, 0.0, RoomKind::Hallway, false, None),
            ],
            heading_rad: 1.0,
            stop: "plant",
            stop_in_front: false,
        };
        assert!(render(&mut stream(1, 0, Purpose::Episodes, 0), &f).is_none());
    }

    #[test]
    fn turns_follow_the_matterport_convention() {
        let e = Vector2::new(1.0, 0.0);
        assert_eq!(turn(&e, &Vector2::new(0.0, 1.0)), Turn::Left);
        assert_eq!(turn(&e, &Vector2::new(0.0, -1.0)), Turn::Right);
        assert_eq!(turn(&e, &Vector2::new(-1.0, 0.05)), Turn::Around);
        assert_eq!(turn(&e, &Vector2::new(1.0, 0.3)), Turn::Straight);
    }
}
