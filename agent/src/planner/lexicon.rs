//! Small word lists the landmark planner needs beyond the vocabulary mapper: head-word
//! synonyms (so "couch" finds a "sofa" and "stairs" a "stair") and the objects that signal a
//! room ("kitchen" -> refrigerator, stove, ...), since object tables list objects, not rooms.

/// The canonical form of a head word: synonyms share one.
pub fn canonical_head(word: &str) -> &str {
    match word {
        "stairs" | "stair" | "staircase" | "stairway" | "stairwell" | "step" | "steps" | "stairstep" => "stairs",
        "door" | "doors" | "doorway" | "doorframe" | "archway" | "arch" | "entrance" | "entryway" | "gate" => "door",
        "couch" | "sofa" | "loveseat" | "sectional" => "sofa",
        "tv" | "television" => "tv",
        "refrigerator" | "fridge" => "refrigerator",
        "picture" | "painting" | "photo" | "art" | "artwork" | "poster" | "portrait" => "picture",
        "rug" | "carpet" | "mat" => "rug",
        "counter" | "countertop" => "counter",
        "bathtub" | "tub" => "bathtub",
        "sink" | "washbasin" | "basin" => "sink",
        "plant" | "flower" | "flowerpot" => "plant",
        "armchair" | "chair" | "stool" => "chair",
        "nightstand" | "dresser" => "nightstand",
        "bookshelf" | "bookcase" | "shelf" | "shelving" => "shelf",
        "pillar" | "column" | "post" => "column",
        "bannister" | "banister" | "railing" | "rail" | "handrail" => "railing",
        "lamp" | "light" | "chandelier" => "lamp",
        other => other,
    }
}

/// Canonical heads so common in Matterport houses that seeing one says little about where the
/// agent is (REVERIE's most frequent object names, and doors where a table lists them).
pub const UBIQUITOUS_HEADS: &[&str] = &[
    "door",
    "picture",
    "chair",
    "window",
    "pillow",
    "lamp",
    "cabinet",
    "curtain",
    "plant",
    "decoration",
    "towel",
    "shelf",
    "frame",
    "vent",
    "box",
    "book",
    "cushion",
    "decor",
    "vase",
    "switch",
    "clock",
    "blind",
    "basket",
    "bottle",
    "container",
];

/// The last word of a phrase.
pub fn head_of(phrase: &str) -> &str {
    phrase.rsplit(' ').next().unwrap_or(phrase)
}

/// Objects whose presence signals the room `phrase` names (singular, normalised), if it names one.
pub fn room_cues(phrase: &str) -> &'static [&'static str] {
    match phrase {
        "kitchen" => &["refrigerator", "stove", "oven", "microwave", "kitchen counter", "kitchen cabinet", "counter"],
        "bathroom" | "restroom" | "toilet" | "washroom" | "powder room" => {
            &["toilet", "bathtub", "shower", "towel", "sink"]
        }
        "bedroom" | "master bedroom" | "guest room" => &["bed", "nightstand", "pillow", "wardrobe"],
        "living room" | "lounge" | "family room" | "sitting room" | "tv room" | "den" => {
            &["sofa", "couch", "coffee table", "tv", "fireplace", "armchair"]
        }
        "dining room" | "dining area" | "dinning room" | "dining" => &["dining table", "dining chair"],
        "office" | "study" => &["desk", "office chair", "monitor", "computer"],
        "laundry room" | "laundry" => &["washing machine", "clothes dryer", "dryer"],
        "closet" => &["clothes", "closet", "shelf"],
        "gym" | "exercise room" | "workout room" => &["exercise machine", "treadmill", "exercise equipment"],
        _ => &[],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn synonyms_share_a_head() {
        assert_eq!(canonical_head("couch"), canonical_head("sofa"));
        assert_eq!(canonical_head("stairs"), canonical_head("stair"));
        assert_eq!(canonical_head("doorway"), "door");
        assert_eq!(canonical_head("table"), "table");
        assert_eq!(head_of("dining table"), "table");
        assert_eq!(head_of("table"), "table");
        assert!(room_cues("kitchen").contains(&"refrigerator"));
        assert!(room_cues("hallway").is_empty());
    }
}
