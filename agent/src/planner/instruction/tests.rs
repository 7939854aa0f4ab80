//! Parses of real R2R train instructions, checked clause by clause.

use super::*;

fn actions(p: &ParsedInstruction) -> Vec<Action> {
    p.clauses.iter().map(|c| c.action).collect()
}

#[test]
fn walk_past_turn_and_stop() {
    // R2R train: "Walk past the bed and turn right. Wait in front of the closed door."
    let p = parse("Walk past the bed and turn right. Wait in front of the closed door. ");
    assert_eq!(p.clauses.len(), 3, "{p:#?}");
    assert_eq!(actions(&p), [Action::Past, Action::Go, Action::Approach]);
    assert_eq!(p.clauses[0].landmarks, ["bed"]);
    assert_eq!((p.clauses[1].turn, p.clauses[1].turn_explicit), (Some(Turn::Right), true));
    assert!(p.clauses[2].stop);
    assert_eq!(p.clauses[2].landmarks, ["closed door", "closed", "door"]);
    assert!(!p.clauses[0].stop && !p.clauses[1].stop);
}

#[test]
fn stairs_give_vertical_but_halls_do_not() {
    let p = parse("Go down the stairs and stop facing into a bathroom.");
    assert_eq!(p.clauses[0].vertical, Some(Vertical::Down));
    assert!(p.clauses[1].stop);
    let p = parse(
        "Leave the bathroom and go down the hall. Take the first left into a bedroom. Stop just inside the door.",
    );
    assert_eq!(p.clauses.len(), 4, "{p:#?}");
    assert_eq!(p.clauses[1].vertical, None);
    assert_eq!(p.clauses[1].landmarks, ["hall"]);
    assert_eq!((p.clauses[2].turn, p.clauses[2].turn_explicit), (Some(Turn::Left), true));
    assert_eq!(p.clauses[3].action, Action::Through);
    assert!(p.clauses[3].stop);
    let p = parse("Walk up the stairs and make a sharp turn right. Stop in front of the end table.");
    assert_eq!(p.clauses[0].vertical, Some(Vertical::Up));
    assert_eq!(p.clauses[0].landmarks, ["stairs"]);
    assert_eq!(p.clauses[1].turn, Some(Turn::Right));
    assert_eq!(p.clauses[2].landmarks, ["table"]);
}

#[test]
fn and_between_nouns_does_not_split() {
    let p = parse("Exit the room and turn left. Walk past the banister rails and desks near the wall.");
    assert_eq!(p.clauses.len(), 3, "{p:#?}");
    assert_eq!(p.clauses[2].action, Action::Past);
    for lm in ["banister rail", "desk", "wall"] {
        assert!(p.clauses[2].landmarks.iter().any(|l| l == lm), "{lm} in {:?}", p.clauses[2].landmarks);
    }
}

#[test]
fn on_your_left_is_not_a_turn() {
    let p =
        parse("With the widescreen display on your left, move forward towards the full height windows and turn right.");
    let first = &p.clauses[0];
    assert_eq!(first.turn, Some(Turn::Left));
    assert!(!first.turn_explicit);
    let last = p.clauses.last().unwrap();
    assert_eq!((last.turn, last.turn_explicit), (Some(Turn::Right), true));
    // "right in front of" is not a direction.
    let p = parse("Stop right in front of the sink.");
    assert_eq!(p.clauses[0].turn, None);
    assert_eq!(p.clauses[0].landmarks, ["sink"]);
}

#[test]
fn through_needs_a_door_word() {
    let p = parse("Walk through the doorway on the right. Exit the room.");
    assert_eq!(actions(&p), [Action::Through, Action::Go]);
    let p = parse("Go through the double doors and wait by the couch.");
    assert_eq!(actions(&p), [Action::Through, Action::Approach]);
    assert!(p.clauses[1].stop);
    assert_eq!(p.clauses[1].landmarks, ["couch"]);
}

#[test]
fn until_becomes_a_to_clause_and_around_the_corner_is_no_u_turn() {
    let p = parse("Turn around and walk around the table until you reach the fireplace.");
    assert_eq!(p.clauses.len(), 3, "{p:#?}");
    assert_eq!(p.clauses[0].turn, Some(Turn::Around));
    assert_eq!(p.clauses[1].turn, None);
    assert_eq!(p.clauses[2].action, Action::Approach);
    assert_eq!(p.clauses[2].landmarks, ["fireplace"]);
}

#[test]
fn what_is_left_is_away() {
    let p = parse("Exit the bedroom into the hallway. Walk out of the kitchen and stop by the fridge.");
    assert_eq!(p.clauses[0].away, ["bedroom"]);
    assert_eq!(p.clauses[0].landmarks, ["hallway"]);
    assert_eq!(p.clauses[1].away, ["kitchen"]);
    assert!(p.clauses[1].landmarks.is_empty());
    assert_eq!(p.clauses[2].landmarks, ["fridge"]);
    assert!(p.clauses[2].away.is_empty());
}

#[test]
fn empty_text_has_no_clauses() {
    assert!(parse("").clauses.is_empty());
    assert!(parse(" . , ;").clauses.is_empty());
}

#[test]
fn turn_back_is_a_u_turn() {
    // Regression: "turn back" (half of the synthetic grammar's about-turns, and R2R's "turn
    // yourself back") parsed as no turn, so the first move went ahead instead of behind.
    let p = parse("Turn back and walk past the coffee table.");
    assert_eq!((p.clauses[0].turn, p.clauses[0].turn_explicit), (Some(Turn::Around), true), "{p:#?}");
    assert!(p.clauses.iter().any(|c| c.landmarks.iter().any(|l| l == "coffee table")), "{p:#?}");
    let p = parse("Turn yourself back towards the stairs.");
    assert_eq!(p.clauses[0].turn, Some(Turn::Around), "{p:#?}");
    // Going back somewhere, or a back door, is no about-turn.
    for text in ["Go back to the kitchen.", "Walk through the back door."] {
        let p = parse(text);
        assert!(p.clauses.iter().all(|c| c.turn.is_none()), "{text}: {p:#?}");
    }
}
