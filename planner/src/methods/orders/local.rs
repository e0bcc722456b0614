//! Local search over the orders: flip one conflict whose constraint binds (only those can
//! gain) while the objective improves ([`descend`]), and perturb the best orders at
//! random, seeded, between rounds ([`perturb`]).

use crate::methods::prm::roadmap::Sampler;
use crate::resources::budget::Budget;

use super::evaluation::Eval;
use super::problem::Times;
use super::{better, Objective};

/// Local search from `sides`: flip single binding conflicts while the objective improves.
pub(super) fn descend(
    ev: &mut Eval<'_>,
    objective: Objective,
    sides: &mut [Option<u8>],
    times: &mut Times,
    budget: &Budget,
) {
    let p = ev.problem;
    loop {
        let mut improved = false;
        for c in 0..p.conflicts.len() {
            if ev.spent(budget) {
                return;
            }
            let Some(s) = sides[c] else { continue };
            let s = s as usize;
            if !p.conflicts[c].possible(1 - s) || !p.holds(c, s, times).1 {
                continue;
            }
            sides[c] = Some(1 - s as u8);
            match ev.times(sides) {
                Some(t) if better(objective.key(&t.arrivals), objective.key(&times.arrivals)) => {
                    *times = t;
                    improved = true;
                }
                _ => sides[c] = Some(s as u8),
            }
        }
        if !improved {
            return;
        }
    }
}

/// Local search from `sides` ([`descend`]), then `rounds` rounds of perturbation (seeded
/// by `seed`): flip two or three binding conflicts of the best orders at random, descend
/// from there, and keep the result when it is better; until the rounds, the binding
/// conflicts or the work ([`Eval::spent`]) run out. The best orders and their times.
pub(super) fn perturb(
    ev: &mut Eval<'_>,
    objective: Objective,
    rounds: usize,
    seed: u64,
    sides: Vec<u8>,
    times: Times,
    budget: &Budget,
) -> (Vec<Option<u8>>, Times) {
    let problem = ev.problem;
    let mut cur: Vec<Option<u8>> = sides.into_iter().map(Some).collect();
    let mut cur_t = times;
    descend(ev, objective, &mut cur, &mut cur_t, budget);
    let (mut best, mut best_t) = (cur.clone(), cur_t.clone());
    let mut rng = Sampler::new(seed ^ 0x6f72_6465_7273);
    for _ in 0..rounds {
        if ev.spent(budget) {
            break;
        }
        // Perturb the best orders: flip two or three binding conflicts at random.
        let binding: Vec<usize> = (0..problem.conflicts.len())
            .filter(|&c| {
                let s = best[c].unwrap_or(0) as usize;
                problem.conflicts[c].possible(1 - s) && problem.holds(c, s, &best_t).1
            })
            .collect();
        if binding.is_empty() {
            break;
        }
        cur.clone_from(&best);
        let flips = 2 + rng.below(2);
        for _ in 0..flips {
            let c = binding[rng.below(binding.len())];
            cur[c] = cur[c].map(|s| 1 - s);
        }
        let Some(t) = ev.times(&cur) else { continue };
        cur_t = t;
        descend(ev, objective, &mut cur, &mut cur_t, budget);
        if better(
            objective.key(&cur_t.arrivals),
            objective.key(&best_t.arrivals),
        ) {
            best.clone_from(&cur);
            best_t = cur_t.clone();
        }
    }
    (best, best_t)
}
