//! Unit tests of the roadmap on spaces with known answers ([`crate::space::fixtures`]).

use super::*;
use crate::space::fixtures;

fn quiet(space: &Space, samples: usize, seed: u64, allow_reverse: bool) -> Roadmap {
    build(space, samples, 6, seed, allow_reverse, &mut |_| {})
}

/// Whether `a` and `b` are joined by feasible edges, direction ignored.
fn joined(rm: &Roadmap, a: usize, b: usize) -> bool {
    let mut next: Vec<Vec<usize>> = vec![Vec::new(); rm.len()];
    for e in &rm.edges {
        next[e.a as usize].push(e.b as usize);
        next[e.b as usize].push(e.a as usize);
    }
    let mut seen = vec![false; rm.len()];
    let mut todo = vec![a];
    seen[a] = true;
    while let Some(v) = todo.pop() {
        for &w in &next[v] {
            if !seen[w] {
                seen[w] = true;
                todo.push(w);
            }
        }
    }
    seen[b]
}

#[test]
fn the_same_seed_gives_the_same_roadmap_and_another_seed_another() {
    let space = fixtures::crossing([1.0, 0.5]).with_tables();
    let a = quiet(&space, 200, 7, false);
    let b = quiet(&space, 200, 7, false);
    assert_eq!(a.states, b.states);
    assert_eq!(a.potentials, b.potentials);
    assert_eq!(a.candidates, b.candidates);
    assert_eq!(a.stats, b.stats);
    let c = quiet(&space, 200, 8, false);
    assert_ne!(a.states, c.states);
    // Start and goal come first whatever the seed.
    for rm in [&a, &c] {
        assert_eq!(rm.state(START), &space.start()[..]);
        assert_eq!(rm.state(GOAL), &space.goal()[..]);
    }
}

#[test]
fn in_a_free_space_every_sample_is_kept_and_start_and_goal_are_joined() {
    let space = fixtures::apart([1.0, 2.0]).with_tables();
    for allow_reverse in [false, true] {
        let mut rm = quiet(&space, 100, 3, allow_reverse);
        assert_eq!(rm.stats.drawn, 100);
        assert_eq!((rm.stats.transferred, rm.stats.dropped), (0, 0));
        assert!(rm.len() >= 102, "{}", rm.len());
        rm.check_all(&space);
        assert_eq!(rm.stats.checked, rm.candidates.len());
        assert_eq!(rm.edges.len(), rm.candidates.len(), "every edge is free");
        assert!(joined(&rm, START, GOAL));
        // Samples lie in the box of the paths, and some on its faces.
        let on_face = (0..rm.len())
            .filter(|&v| {
                let x = rm.state(v);
                assert!(x
                    .iter()
                    .zip(&space.lengths)
                    .all(|(s, l)| (0.0..=*l).contains(s)));
                x.iter()
                    .zip(&space.lengths)
                    .any(|(s, l)| *s == 0.0 || s == l)
            })
            .count();
        assert!(on_face > 2, "{on_face}");
    }
}

#[test]
fn vertices_are_usable_and_directed_edges_never_move_a_robot_backwards() {
    let space = fixtures::crossing([1.0, 1.0]).with_tables();
    let mut rm = quiet(&space, 300, 1, false);
    // Samples that collided were transferred, not kept where they were.
    assert!(rm.stats.transferred > 0);
    for v in 0..rm.len() {
        let x = rm.state(v);
        assert!(space.collision_free(x), "vertex {v} at {x:?} collides");
        assert!(rm.potentials[v] <= space.safety.u_max);
    }
    for &(a, b) in &rm.candidates {
        let (a, b) = (rm.state(a as usize), rm.state(b as usize));
        assert!(a.iter().zip(b).all(|(x, y)| x <= y), "{a:?} -> {b:?}");
    }
    // Around the crossing, some candidates collide: not every one is an edge.
    rm.check_all(&space);
    assert!(rm.edges.len() < rm.candidates.len());
    assert!(joined(&rm, START, GOAL));
    // The delay plan, when there is one, runs from start to goal.
    if let Some(plan) = &rm.delay_plan {
        assert_eq!((plan[0], *plan.last().unwrap()), (START, GOAL));
    }
}

#[test]
fn the_sampler_is_uniform_and_reproducible() {
    let mut a = Sampler::new(5);
    let mut b = Sampler::new(5);
    let xs: Vec<f64> = (0..10_000).map(|_| a.unit()).collect();
    assert!(xs.iter().all(|&x| (0.0..1.0).contains(&x)));
    assert!(xs.iter().zip((0..).map(|_| b.unit())).all(|(x, y)| *x == y));
    let mean = xs.iter().sum::<f64>() / xs.len() as f64;
    assert!((mean - 0.5).abs() < 0.02, "{mean}");
    let mut counts = [0usize; 7];
    for _ in 0..7000 {
        counts[a.below(7)] += 1;
    }
    assert!(
        counts.iter().all(|&c| (800..1200).contains(&c)),
        "{counts:?}"
    );
}
