//! The pairwise tables and the lazy roadmap give the answers of the exact checks they
//! replace: a table state is usable exactly when the exact inflated test says so (with the
//! same potential), every table edge check is confirmed by the exact check at ten times
//! the resolution, and the lazy search finds the path of the fully checked roadmap.

use std::path::Path as FsPath;

use paracord_planner::roadmap::{self, START};
use paracord_planner::scenario::Scenario;
use paracord_planner::search::{astar, Adjacency};
use paracord_planner::space::Space;
use proptest::prelude::*;

fn scenario(name: &str) -> Scenario {
    let file = format!("{}/../config/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Scenario::load(FsPath::new(&file)).unwrap()
}

const SHIPPED: [&str; 5] = [
    "paper-experiment",
    "paper-two-robots",
    "paper-three-robots",
    "intersection-four",
    "warehouse-eight",
];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// At grid states, the table and the exact test agree on usability and potential.
    #[test]
    fn table_states_match_the_exact_test(which in 0..SHIPPED.len(), fractions in prop::collection::vec(0.0f64..=1.0, 8)) {
        let space = Space::new(&scenario(SHIPPED[which])).with_tables();
        let t = space.tables.clone().unwrap();
        let m = space.dim();
        let k: Vec<usize> = (0..m).map(|i| t.snap(i, fractions[i] * space.lengths[i])).collect();
        let x: Vec<f64> = (0..m).map(|i| t.at(i, k[i])).collect();
        let exact = space.usable(&x);
        let table = t.usable(&k);
        prop_assert_eq!(exact.is_some(), table.is_some(), "state {:?}", x);
        if let (Some(a), Some(b)) = (exact, table) {
            prop_assert!((a - b).abs() <= 1e-5 * (1.0 + a), "potential {} vs {}", a, b);
        }
    }
}

/// Every edge the tables accept is free at ten times the resolution under the plain
/// margin (no inflation): the snapping is covered by the inflation.
#[test]
fn table_edges_are_free_when_checked_ten_times_finer() {
    for name in ["paper-experiment", "paper-three-robots", "warehouse-eight"] {
        let sc = scenario(name);
        let space = Space::new(&sc).with_tables();
        let mut rm = roadmap::build(&space, 400, 8, 7, false, &mut |_| {});
        rm.check_all(&space);
        assert!(!rm.edges.is_empty(), "{name}: no edges to test");
        let fleet = space.fleet();
        let fine = space.step / 10.0;
        for e in rm.edges.iter().take(3000) {
            let (a, b) = (rm.state(e.a as usize), rm.state(e.b as usize));
            let n = space.pieces(a, b, fine);
            for j in 0..=n {
                let f = j as f64 / n as f64;
                let x: Vec<f64> = a.iter().zip(b).map(|(p, q)| p + (q - p) * f).collect();
                assert!(
                    fleet.first_collision(&x, space.margin, &[]).is_none(),
                    "{name}: edge {}-{} collides at {x:?}",
                    e.a,
                    e.b
                );
            }
        }
    }
}

/// The lazy search (edges checked when reached) finds the same path, at the same cost, as
/// the search on the roadmap with every edge checked first.
#[test]
fn lazy_search_finds_the_path_of_the_checked_roadmap() {
    for name in SHIPPED {
        let sc = scenario(name);
        let space = Space::new(&sc).with_tables();
        for mu in [0.0, sc.params.mu] {
            let lazy = roadmap::build(&space, 600, 10, 3, false, &mut |_| {});
            let adj = Adjacency::new(&lazy);
            let a = astar(&space, &lazy, &adj, mu);
            let mut full = roadmap::build(&space, 600, 10, 3, false, &mut |_| {});
            full.check_all(&space);
            let b = astar(&space, &full, &Adjacency::new(&full), mu);
            match (a, b) {
                (Some(a), Some(b)) => {
                    assert_eq!(a.vertices, b.vertices, "{name}, mu {mu}");
                    assert_eq!(a.cost, b.cost, "{name}, mu {mu}");
                    assert_eq!(a.vertices[0], START);
                }
                (None, None) => {}
                (a, b) => panic!("{name}, mu {mu}: lazy {a:?} vs checked {b:?}"),
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Snapping picks the nearest grid point, the goal included, though the last gap of a
    /// path is usually shorter than the others.
    #[test]
    fn snap_picks_the_nearest_grid_point_including_the_goal(which in 0..SHIPPED.len(), f in 0.0f64..=1.0) {
        let space = Space::new(&scenario(SHIPPED[which])).with_tables();
        let t = space.tables.clone().unwrap();
        for i in 0..space.dim() {
            let l = space.lengths[i];
            prop_assert_eq!(t.at(i, t.snap(i, l)), l, "robot {} goal", i);
            let s = f * l;
            let k = t.snap(i, s);
            let d = (t.at(i, k) - s).abs();
            prop_assert!(d <= t.spacing() / 2.0 + 1e-12, "robot {i}: {d} from s = {s}");
            for other in [k.saturating_sub(1), k + 1] {
                let g = t.at(i, other);
                prop_assert!((g - s).abs() >= d - 1e-12, "robot {i}: {g} is nearer to {s} than {}", t.at(i, k));
            }
        }
    }
}
