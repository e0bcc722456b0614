//! The tables' tests: cells against the direct footprint test and potential, pairs that
//! never meet storing nothing, the sparse layout and the obstacle's shortcut losing no
//! cell, grid points snapping back.

use paracord_shared::footprint::Footprint;
use paracord_shared::path::{point, straight, Path};

use super::*;

const STEP: f64 = 0.05;

/// Robots with discs of 0.3 m on the straight paths `from -> to`, their inflation
/// (half a step on a straight path) and the default safety map.
fn robots(ends: &[([f64; 2], [f64; 2])]) -> (Vec<Path>, Vec<Footprint>, Vec<f64>) {
    let paths: Vec<Path> = ends
        .iter()
        .map(|(a, b)| straight(point(a[0], a[1]), point(b[0], b[1])).unwrap())
        .collect();
    let fps = vec![Footprint::circle(0.3).unwrap(); ends.len()];
    let inflation = vec![STEP / 2.0; ends.len()];
    (paths, fps, inflation)
}

/// The default safety map, or one with a low `u_max` whose forbidden region reaches
/// beyond the collisions.
fn safety(u_max: f64) -> SafetyParams {
    SafetyParams::new(1.0, 1.0, u_max).unwrap()
}

fn tables(
    paths: &[Path],
    fps: &[Footprint],
    inflation: &[f64],
    margin: f64,
    safety: SafetyParams,
) -> PairTables {
    let fleet = Fleet {
        paths,
        footprints: fps,
    };
    PairTables::new(fleet, inflation, margin, safety, STEP)
}

#[test]
fn cells_agree_with_the_direct_footprint_test_and_potential() {
    // Crossing at right angles near both midpoints, with a margin; B's path is 10.01 m
    // long, so its last grid gap is shorter than the others.
    let (paths, fps, inflation) = robots(&[([-5.0, 0.0], [5.0, 0.0]), ([0.3, -5.0], [0.3, 5.01])]);
    let margin = 0.1;
    // Forbidden where d_e < 0.876 m, which states 0.76 m apart (discs and need) and
    // more reach.
    let safety = safety(0.01);
    let t = tables(&paths, &fps, &inflation, margin, safety);
    let fleet = Fleet {
        paths: &paths,
        footprints: &fps,
    };
    let need = margin + inflation[0] + inflation[1];
    let (mut colliding, mut forbidden, mut with_potential) = (0, 0, 0);
    // Every third grid point of each robot, and both last points.
    let ks = |i: usize| (0..=t.last[i]).step_by(3).chain([t.last[i]]);
    for ka in ks(0) {
        for kb in ks(1) {
            let s = [t.at(0, ka), t.at(1, kb)];
            let placed_a = fps[0].place(&paths[0].pose(s[0]));
            let placed_b = fps[1].place(&paths[1].pose(s[1]));
            let collide = collides(&placed_a, &placed_b, need);
            let u = fleet.risk(&s, &safety).potential;
            let table = t.usable(&[ka, kb]);
            assert_eq!(t.pair_ok(0, 1, ka, kb), table.is_some());
            assert_eq!(t.pair_ok(1, 0, kb, ka), table.is_some());
            if collide {
                colliding += 1;
                assert_eq!(table, None, "{s:?} collides");
                continue;
            }
            // d_eij is held as f32: the potential agrees to its precision, and the
            // forbidden test but right at u_max.
            if (u - safety.u_max).abs() < 1e-6 {
                continue;
            }
            if u > safety.u_max {
                forbidden += 1;
                assert_eq!(table, None, "{s:?} is forbidden (U = {u})");
            } else {
                let tu = table.unwrap_or_else(|| panic!("{s:?} is usable (U = {u})"));
                assert!((tu - u).abs() <= 1e-5 * (1.0 + u), "{s:?}: {tu} vs {u}");
                with_potential += usize::from(u > 0.0);
            }
        }
    }
    assert!(
        colliding > 100 && forbidden > 10 && with_potential > 10,
        "{colliding} {forbidden} {with_potential}"
    );
    assert_eq!(t.meets(0), &[1]);
    let stats = t.stats();
    assert_eq!(stats.near_pairs, 1);
    assert!(stats.stored_blocks > 0 && stats.stored_blocks <= stats.near_blocks);
    assert!(stats.computed_cells > 0);
}

#[test]
fn robots_that_never_come_near_store_nothing() {
    let (paths, fps, inflation) = robots(&[
        ([0.0, 0.0], [10.0, 0.0]),
        ([0.0, 100.0], [10.0, 100.0]),
        ([0.0, 3.0], [10.0, 3.0]),
    ]);
    let t = tables(&paths, &fps, &inflation, 0.0, safety(10.0));
    // Robots 0 and 2 are 3 m apart, more than d* = 1 m beyond their discs and need:
    // no pair meets.
    for k in [
        [0, 0, 0],
        [100, 200, 300],
        [t.last[0], t.last[1], t.last[2]],
    ] {
        assert_eq!(t.usable(&k), Some(0.0));
    }
    assert!((0..3).all(|i| t.meets(i).is_empty()));
    let stats = t.stats();
    assert_eq!((stats.near_pairs, stats.near_blocks), (0, 0));
    assert_eq!((stats.stored_blocks, stats.computed_cells), (0, 0));
}

#[test]
fn the_sparse_layout_and_the_obstacle_shortcut_lose_no_cell() {
    // Long lines through one area at small angles (near along much of their length),
    // one far away, one crossing: every cell the rows leave out is free with no
    // potential, `in_obstacle` answers as the cell itself at several thresholds, and
    // the estimate is what is laid out.
    let (paths, fps, inflation) = robots(&[
        ([-20.0, -1.0], [20.0, 1.0]),
        ([-20.0, 1.0], [20.0, -1.0]),
        ([-20.0, 0.5], [20.0, 0.0]),
        ([0.0, -20.0], [0.5, 20.0]),
        ([-20.0, 50.0], [20.0, 50.0]),
    ]);
    let margin = 0.05;
    let safety = SafetyParams::new(1.0, 1.5, 2.0).unwrap();
    let t = tables(&paths, &fps, &inflation, margin, safety);
    let fleet = Fleet {
        paths: &paths,
        footprints: &fps,
    };
    let (mut skipped, mut obstacle) = (0usize, 0usize);
    for i in 0..5 {
        for j in i + 1..5 {
            let blocks = t.near_blocks(i, j);
            let near = |a: usize, b: usize| {
                blocks
                    .iter()
                    .any(|(ra, rb)| ra.contains(&a) && rb.contains(&b))
            };
            let thresholds = [0.0, 0.1, 1.0, safety.u_max];
            let kept: Vec<_> = thresholds
                .iter()
                .map(|&u| t.obstacle_blocks(i, j, u))
                .collect();
            for a in (0..=t.last[i]).step_by(7) {
                for b in (0..=t.last[j]).step_by(7) {
                    // The truth at the poses, apart from the tables.
                    let (pa, ka) = paths[i].pose_and_curvature(t.at(i, a));
                    let (pb, kb) = paths[j].pose_and_curvature(t.at(j, b));
                    let need = margin + inflation[i] + inflation[j];
                    let collide = collides(&fps[i].place(&pa), &fps[j].place(&pb), need);
                    let u = safety.potential(pair_distance(
                        &EstimatedPath::at(&pa, ka),
                        pa.position,
                        &EstimatedPath::at(&pb, kb),
                        pb.position,
                    ));
                    if !near(a, b) {
                        skipped += 1;
                        assert!(
                            !collide && u == 0.0,
                            "a left-out cell ({i} {a}, {j} {b}) collides or has U = {u}"
                        );
                    }
                    for (k, &threshold) in thresholds.iter().enumerate() {
                        // The cells hold d_eij as f32: skip states right at a threshold.
                        if !collide && (u - threshold).abs() <= 1e-5 * (1.0 + u) {
                            continue;
                        }
                        let want = collide || u > threshold;
                        assert_eq!(t.in_obstacle(i, j, a, b, threshold), want);
                        if want {
                            obstacle += 1;
                            let inside = kept[k]
                                .iter()
                                .any(|(ra, rb)| ra.contains(&a) && rb.contains(&b));
                            assert!(inside, "({i} {a}, {j} {b}) at {threshold}: no block");
                        }
                    }
                }
            }
        }
    }
    assert!(skipped > 1000 && obstacle > 100, "{skipped} {obstacle}");
    assert!(t.meets(4).is_empty());
    assert_eq!(
        layout_bytes(fleet, &inflation, margin, safety, STEP) as usize
            + t.robots
                .iter()
                .map(|r| r.positions.len() * SAMPLE_BYTES)
                .sum::<usize>(),
        {
            let fresh = tables(&paths, &fps, &inflation, margin, safety);
            fresh.stats().bytes
        }
    );
}

#[test]
fn grid_points_snap_back_and_the_goal_is_on_the_grid() {
    let (paths, fps, inflation) = robots(&[([0.0, 0.0], [10.01, 0.0]), ([0.0, 5.0], [3.0, 5.0])]);
    let t = tables(&paths, &fps, &inflation, 0.0, safety(10.0));
    assert_eq!(t.spacing(), STEP / 2.0);
    for (i, path) in paths.iter().enumerate() {
        let l = path.length();
        assert_eq!(t.at(i, t.last[i]), l, "the last grid point is the goal");
        assert!(t.at(i, t.last[i] - 1) < l);
        for k in 0..=t.last[i] {
            assert_eq!(t.snap(i, t.at(i, k)), k);
        }
        // Any arc length snaps to a nearest grid point, one of those around it.
        for j in 0..=1000 {
            let s = l * j as f64 / 1000.0;
            let k = t.snap(i, s);
            let (lo, hi) = t.around(i, s);
            assert!(k == lo || k == hi, "{s}: {k} not in {lo}..={hi}");
            let d = (t.at(i, k) - s).abs();
            assert!(d <= (t.at(i, lo) - s).abs() && d <= (t.at(i, hi) - s).abs());
            assert!(d <= t.spacing() / 2.0 + 1e-12);
        }
    }
}
