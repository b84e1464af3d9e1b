use super::*;
use beobot_map::movingai::MovingAiMap;
use nalgebra::Point2;
use proptest::prelude::*;

fn map(rows: &[&str]) -> MovingAiMap {
    let text = format!(
        "type octile\nheight {}\nwidth {}\nmap\n{}\n",
        rows.len(),
        rows[0].len(),
        rows.join("\n")
    );
    MovingAiMap::parse(&text).unwrap()
}

#[test]
fn open_field_costs_octile_distance() {
    let m = map(&["......", "......", "......", "......"]);
    let p = astar(&m, (0, 0), (5, 3), &AstarParams::default()).unwrap();
    // 3 diagonal + 2 straight steps.
    assert!((p.cost - (3.0 * SQRT_2 + 2.0)).abs() < 1e-12);
    assert_eq!(p.cells.first(), Some(&(0, 0)));
    assert_eq!(p.cells.last(), Some(&(5, 3)));
    assert_eq!(p.cells.len(), 6);
}

#[test]
fn corner_cutting_rule() {
    // From (0,1) to (1,0): the diagonal passes the blocked (0,0).
    let m = map(&["@.", ".."]);
    let no_cut = astar(&m, (0, 1), (1, 0), &AstarParams::default()).unwrap();
    assert_eq!(no_cut.cost, 2.0);
    let cut = astar(
        &m,
        (0, 1),
        (1, 0),
        &AstarParams {
            corner_cutting: true,
        },
    )
    .unwrap();
    assert!((cut.cost - SQRT_2).abs() < 1e-12);
}

#[test]
fn errors_are_typed() {
    let m = map(&[".@.", ".@.", ".@."]);
    assert!(matches!(
        astar(&m, (0, 0), (2, 2), &AstarParams::default()),
        Err(AstarError::Unreachable { .. })
    ));
    assert_eq!(
        astar(&m, (0, 0), (1, 1), &AstarParams::default()),
        Err(AstarError::GoalBlocked(1, 1))
    );
    assert!(matches!(
        astar(&m, (0, 0), (3, 0), &AstarParams::default()),
        Err(AstarError::OutOfGrid { which: "goal", .. })
    ));
    let same = astar(&m, (0, 0), (0, 0), &AstarParams::default()).unwrap();
    assert_eq!((same.cost, same.cells.len()), (0.0, 1));
}

#[test]
fn water_is_not_entered_from_land() {
    let m = map(&["..W..", "..W..", "..W.."]);
    assert!(matches!(
        astar(&m, (0, 1), (4, 1), &AstarParams::default()),
        Err(AstarError::Unreachable { .. })
    ));
}

#[test]
fn entry_costs_are_charged_on_entry_only() {
    // A 3x1 strip with costs [5, 0.5, 0.25]: 1 + 0.5 + 1 + 0.25, the start's 5 not charged.
    let g = CostMap {
        width: 3,
        height: 1,
        costs: vec![5.0, 0.5, 0.25],
    };
    let p = astar(&g, (0, 0), (2, 0), &AstarParams::default()).unwrap();
    assert!((p.cost - 2.75).abs() < 1e-12);
    // Expensive middle row: the detour through the free bottom row is cheaper.
    let g = CostMap {
        width: 3,
        height: 2,
        costs: vec![0.0, 3.0, 0.0, 0.0, 0.0, 0.0],
    };
    let p = astar(&g, (0, 0), (2, 0), &AstarParams::default()).unwrap();
    assert!((p.cost - 2.0 * SQRT_2).abs() < 1e-12);
    assert_eq!(p.cells, vec![(0, 0), (1, 1), (2, 0)]);
}

#[test]
fn path_consistency_cost_hand_worked() {
    // 5x5 free map with one obstacle at (4, 4); previous path along column 0.
    let mut cells = vec![0.0f32; 25];
    cells[24] = 1.0;
    let d = OccupancyGrid::from_cells(5, 5, 0.15, Point2::origin(), cells).unwrap();
    let b = beobot_map::blur::blurred(&d, &beobot_map::blur::BlurParams::default()).unwrap();
    let path: Vec<(usize, usize)> = (0..5).map(|r| (0, r)).collect();
    let f = path_consistency_costs(&d, &b, &path, &PathBiasParams::default()).unwrap();
    let lambda = 50f32.sqrt();
    // (2, 0): B = 1 - sqrt(2^2 + 4^2)/sqrt(50), bias = 2 / lambda.
    let want = (1.0 - 20f32.sqrt() / 50f32.sqrt()) + 2.0 / lambda;
    assert!((f.entry_cost(2, 0).unwrap() as f32 - want).abs() < 1e-6);
    // (3, 3) is within 2 cells of the obstacle: bias zeroed, B = 1 - sqrt(2)/sqrt(50) = 0.8.
    assert!((f.entry_cost(3, 3).unwrap() as f32 - 0.8).abs() < 1e-6);
    // (4, 3): B = 1 - 1/sqrt(50) = 0.859 < cap.
    assert!((f.entry_cost(4, 3).unwrap() as f32 - (1.0 - 1.0 / lambda)).abs() < 1e-6);
    assert_eq!(f.entry_cost(4, 4), None);
    // Far cell capped: (4, 0) has B = 0.2 + 0 ... bias 4/lambda = 0.566 -> 0.766, below cap.
    let unknown = OccupancyGrid::from_cells(5, 5, 0.15, Point2::origin(), vec![-1.0; 25]).unwrap();
    let bu = beobot_map::blur::blurred(&unknown, &beobot_map::blur::BlurParams::default()).unwrap();
    let fu = path_consistency_costs(&unknown, &bu, &path, &PathBiasParams::default()).unwrap();
    assert!((fu.entry_cost(4, 0).unwrap() as f32 - 0.99).abs() < 1e-6);
}

/// Plain Dijkstra over the same step rule, the reference for the property tests.
fn dijkstra<G: CostGrid>(g: &G, s: (usize, usize), t: (usize, usize), cut: bool) -> Option<f64> {
    let (w, h) = (g.width(), g.height());
    let cost = |x: i64, y: i64| -> Option<f64> {
        if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
            return None;
        }
        g.entry_cost(x as usize, y as usize)
            .filter(|c| !c.is_nan())
            .map(|c| c.max(0.0))
    };
    let mut dist = vec![f64::INFINITY; w * h];
    let mut done = vec![false; w * h];
    dist[s.1 * w + s.0] = 0.0;
    loop {
        let mut best = None;
        for i in 0..w * h {
            if !done[i] && dist[i].is_finite() && best.is_none_or(|b: usize| dist[i] < dist[b]) {
                best = Some(i);
            }
        }
        let u = best?;
        if u == t.1 * w + t.0 {
            return Some(dist[u]);
        }
        done[u] = true;
        let (x, y) = ((u % w) as i64, (u / w) as i64);
        for dy in -1..=1i64 {
            for dx in -1..=1i64 {
                if dx == 0 && dy == 0 {
                    continue;
                }
                let Some(c) = cost(x + dx, y + dy) else {
                    continue;
                };
                if dx != 0
                    && dy != 0
                    && !cut
                    && (cost(x + dx, y).is_none() || cost(x, y + dy).is_none())
                {
                    continue;
                }
                let step = if dx != 0 && dy != 0 { SQRT_2 } else { 1.0 };
                let v = (y + dy) as usize * w + (x + dx) as usize;
                if dist[u] + step + c < dist[v] {
                    dist[v] = dist[u] + step + c;
                }
            }
        }
    }
}

fn cost_map() -> impl Strategy<Value = CostMap> {
    (1usize..14, 1usize..14).prop_flat_map(|(w, h)| {
        proptest::collection::vec(
            prop_oneof![3 => Just(0.0f32), 1 => Just(f32::INFINITY), 1 => 0.0f32..2.0],
            w * h,
        )
        .prop_map(move |costs| CostMap {
            width: w,
            height: h,
            costs,
        })
    })
}

#[test]
fn distance_transform_matches_brute_force_by_hand() {
    // Seeds at (0,0) and (4,2) on a 5x3 grid.
    let mut f = vec![f32::INFINITY; 15];
    f[0] = 0.0;
    f[2 * 5 + 4] = 0.0;
    let d = squared_distance_transform(&f, 5, 3);
    assert_eq!(d[2 * 5], 4.0); // (0,2): 2 rows below the first seed
    assert_eq!(d[2], 4.0); // (2,0): 2 from (0,0), 2^2 + 2^2 from (4,2)
    assert_eq!(d[5 + 2], 5.0); // (2,1): 2^2 + 1^2 from either seed
    assert!(
        squared_distance_transform(&[f32::INFINITY; 6], 3, 2)
            .iter()
            .all(|v| v.is_infinite())
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn distance_transform_is_exact(w in 1usize..20, h in 1usize..20, seeds in proptest::collection::vec((0usize..20, 0usize..20), 0..6)) {
        let seeds: Vec<(usize, usize)> = seeds.into_iter().filter(|&(c, r)| c < w && r < h).collect();
        let mut f = vec![f32::INFINITY; w * h];
        for &(c, r) in &seeds { f[r * w + c] = 0.0; }
        let d = squared_distance_transform(&f, w, h);
        for r in 0..h {
            for c in 0..w {
                let want = seeds.iter().map(|&(sc, sr)| {
                    let (dx, dy) = (sc as f32 - c as f32, sr as f32 - r as f32);
                    dx * dx + dy * dy
                }).fold(f32::INFINITY, f32::min);
                prop_assert_eq!(d[r * w + c], want);
            }
        }
    }

    #[test]
    fn astar_cost_equals_dijkstra(g in cost_map(), a in any::<(u8, u8, u8, u8)>(), cut in any::<bool>()) {
        let s = (a.0 as usize % g.width, a.1 as usize % g.height);
        let t = (a.2 as usize % g.width, a.3 as usize % g.height);
        let params = AstarParams { corner_cutting: cut };
        let reference = if s == t { Some(0.0) } else { dijkstra(&g, s, t, cut) };
        match astar(&g, s, t, &params) {
            Ok(p) => {
                let r = reference.expect("A* found a path Dijkstra did not");
                // The open list orders by f quantised to 2^-24; costs agree far below that.
                prop_assert!((p.cost - r).abs() < 1e-6, "A* {} vs Dijkstra {}", p.cost, r);
                let (dx, dy) = (s.0.abs_diff(t.0) as f64, s.1.abs_diff(t.1) as f64);
                let octile = dx.max(dy) + (SQRT_2 - 1.0) * dx.min(dy);
                prop_assert!(p.cost >= octile - 1e-9);
                // The path is connected, enters no blocked cell and its cost adds up.
                let mut sum = 0.0;
                for pair in p.cells.windows(2) {
                    let ((x0, y0), (x1, y1)) = (pair[0], pair[1]);
                    let (ddx, ddy) = (x0.abs_diff(x1), y0.abs_diff(y1));
                    prop_assert!(ddx <= 1 && ddy <= 1 && ddx + ddy > 0);
                    let c = g.entry_cost(x1, y1);
                    prop_assert!(c.is_some());
                    sum += if ddx + ddy == 2 { SQRT_2 } else { 1.0 } + c.unwrap();
                }
                prop_assert!((sum - p.cost).abs() < 1e-9);
            }
            Err(AstarError::Unreachable { .. }) => prop_assert!(reference.is_none()),
            Err(AstarError::GoalBlocked(..)) => prop_assert!(g.entry_cost(t.0, t.1).is_none()),
            Err(e) => prop_assert!(false, "unexpected {e}"),
        }
    }

    #[test]
    fn reused_buffers_give_the_same_answers(g in cost_map(), qs in proptest::collection::vec(any::<(u8, u8, u8, u8)>(), 1..6)) {
        let mut search = AstarSearch::new();
        for a in qs {
            let s = (a.0 as usize % g.width, a.1 as usize % g.height);
            let t = (a.2 as usize % g.width, a.3 as usize % g.height);
            let fresh = astar(&g, s, t, &AstarParams::default());
            prop_assert_eq!(search.find(&g, s, t, &AstarParams::default()), fresh);
        }
    }
}
