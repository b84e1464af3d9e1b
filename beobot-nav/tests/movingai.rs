//! Real data: A* without corner cutting reproduces every optimal length listed in the MovingAI
//! scenario files of the bundled maps (three 256x256 street maps and the Dragon Age arena).

use beobot_map::movingai::{MovingAiMap, parse_scenarios};
use beobot_nav::astar::{AstarParams, AstarSearch};

fn check(name: &str) -> usize {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../testdata/planning/");
    let map = MovingAiMap::parse(&std::fs::read_to_string(format!("{dir}{name}")).unwrap())
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let scens =
        parse_scenarios(&std::fs::read_to_string(format!("{dir}{name}.scen")).unwrap()).unwrap();
    assert!(!scens.is_empty());
    let mut search = AstarSearch::new();
    for (i, s) in scens.iter().enumerate() {
        assert_eq!((s.map_width, s.map_height), (map.width, map.height));
        let p = search
            .find(&map, s.start, s.goal, &AstarParams::default())
            .unwrap_or_else(|e| panic!("{name} scenario {i}: {e}"));
        assert!(
            (p.cost - s.optimal_length).abs() < 1e-3,
            "{name} scenario {i}: {} vs optimal {}",
            p.cost,
            s.optimal_length
        );
    }
    scens.len()
}

#[test]
fn street_and_game_maps_match_optimal_lengths() {
    let n: usize = [
        "Berlin_0_256.map",
        "London_0_256.map",
        "Sydney_0_256.map",
        "arena.map",
    ]
    .iter()
    .map(|m| check(m))
    .sum();
    // Every scenario of the four files was checked.
    assert_eq!(n, 930 + 1000 + 900 + 160);
}
