//! The label tables of the real data directory.

mod eval_support;

use eval_support::data_dir;
use vlnbound_r2r::labels::{LabelLists, MatterportLabels, ScanNetLabels, is_structural};

#[test]
fn matterport_and_scannet_tables_map_to_nyu40_and_mpcat40() {
    let Some(data) = data_dir() else { return };
    let mp = MatterportLabels::load(&data).unwrap();
    assert_eq!(mp.len(), 1659);
    let sofa_chair = mp.get("sofa#chair").unwrap();
    assert_eq!((sofa_chair.mpcat40.as_deref(), sofa_chair.nyu40.as_deref()), (Some("chair"), Some("chair")));
    assert_eq!(mp.mpcat40_of("door frame"), "door");
    assert_eq!(mp.mpcat40_of("kitchen island"), "counter");
    assert!(is_structural(mp.mpcat40_of("ceiling")) && !is_structural(mp.mpcat40_of("rug")));
    assert_eq!(mp.mpcat40_of("rug"), "floor", "mpcat40 files rugs under floor");
    assert!(mp.is_structural("floor /otherroom") && mp.is_structural("wall") && mp.is_structural("crown molding"));
    assert!(
        !mp.is_structural("rug")
            && !mp.is_structural("door mat")
            && !mp.is_structural("chair")
            && !mp.is_structural("gizmo")
    );
    // Every row has an mpcat40 name, and its index agrees with the mpcat40 list.
    let lists = LabelLists::load(&data).unwrap();
    for l in mp.iter() {
        let (Some(k), Some(name)) = (l.mpcat40_index, l.mpcat40.as_deref()) else {
            panic!("row `{}` has no mpcat40", l.raw_category)
        };
        assert_eq!(lists.mpcat40[k as usize], name, "row `{}`", l.raw_category);
    }

    let sn = ScanNetLabels::load(&data).unwrap();
    let office = sn.get("office chair").unwrap();
    assert_eq!((office.nyu40_id, office.mpcat40.as_deref()), (Some(5), Some("chair")));
    // The row that lacks its mpcat40 columns still parses.
    assert_eq!(sn.get("furnace").unwrap().mpcat40, None);
    // ScanNet200 ids index the raw table (official id 2 is `chair`, id 3 `floor`); variant
    // spellings share an id, and ScanNet200's name is one of them.
    for (name, id) in &lists.scannet200 {
        assert!(sn.with_id(*id).any(|l| &l.raw_category == name), "ScanNet200 `{name}` (id {id})");
    }
    assert_eq!(sn.with_id(2).next().unwrap().raw_category, "chair");
    assert!(sn.with_id(39).count() > 1);
}

#[test]
fn class_lists_have_their_sizes_and_esam_swaps_chair_and_floor() {
    let Some(data) = data_dir() else { return };
    let lists = LabelLists::load(&data).unwrap();
    assert_eq!((lists.scannet20.len(), lists.scannet18.len(), lists.scannet200.len()), (20, 18, 200));
    assert_eq!((lists.mpcat40.len(), lists.nyu40.len()), (42, 40));
    assert_eq!(lists.nyu40[4], "chair", "NYU40 id 5 is chair");
    // ScanNet20 names are NYU40 names, except mmdetection3d's `showercurtrain` typo.
    for (name, id) in &lists.scannet20 {
        let expected = if name == "showercurtrain" { "shower curtain" } else { name.as_str() };
        assert_eq!(lists.nyu40[*id as usize - 1], expected, "ScanNet20 `{name}` has NYU40 id {id}");
    }
    let official: Vec<&str> = lists.scannet200.iter().map(|(n, _)| n.as_str()).collect();
    let esam: Vec<&str> = lists.scannet200_esam.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(&official[..3], ["wall", "chair", "floor"]);
    assert_eq!(&esam[..3], ["wall", "floor", "chair"]);
    assert_eq!(official[3..], esam[3..], "only entries 1 and 2 differ");
    let ids = |l: &[(String, u32)]| l.iter().map(|(_, i)| *i).collect::<Vec<_>>();
    assert_eq!(ids(&lists.scannet200), ids(&lists.scannet200_esam), "the ids stay in place");
}
