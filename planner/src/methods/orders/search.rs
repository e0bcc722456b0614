//! Choosing the orders ([`search`]): every combination when few conflicts have two
//! possible sides ([`EXHAUSTIVE`]), else a first pass conflict by conflict in the order the
//! robots reach them, then local search from it and from first come, first served
//! ([`super::local`]).

use crate::resources::budget::Budget;

use super::evaluation::Eval;
use super::local::{descend, perturb};
use super::problem::{Problem, Times};
use super::{better, Objective, Rule};

/// At most this many conflicts with two possible sides are searched exhaustively.
pub const EXHAUSTIVE: usize = 14;

/// The planner's cap on the work of the local search ([`Settings::work`]): 10 to 30 s
/// here, which 16 robots do not reach (dense-warehouse-16 takes a tenth of it).
pub const WORK: u64 = 1_000_000_000;

/// Orders found and their times.
#[derive(Clone, Debug)]
pub struct Found {
    /// The side of each conflict (0: its `i` first, 1: its `j` first).
    pub sides: Vec<u8>,
    /// Their least passing times.
    pub times: Times,
    /// Orders evaluated.
    pub evaluated: usize,
    /// How the orders were found.
    pub how: &'static str,
}

/// Settings of [`search`].
#[derive(Clone, Copy, Debug)]
pub struct Settings {
    /// What to minimise.
    pub objective: Objective,
    /// The first pass's rule.
    pub rule: Rule,
    /// Local search and perturbation after the first pass (off: the first pass alone, as
    /// the first-come-first-served baseline).
    pub improve: bool,
    /// Rounds of perturbation after the first local optimum.
    pub rounds: usize,
    /// Seed of the perturbation.
    pub seed: u64,
    /// At most this many conflicts with two possible sides are searched exhaustively.
    pub exhaustive: usize,
    /// Local search and perturbation stop once the evaluations of orders have visited
    /// this many nodes and constraints in all (a count, not a time, so that the plan is
    /// the same on every machine; about 10 ns each here).
    pub work: u64,
}

impl Settings {
    /// The planner's settings: greedy first pass, local search, `rounds` perturbations.
    pub fn planner(objective: Objective, seed: u64) -> Settings {
        Settings {
            objective,
            rule: Rule::Greedy,
            improve: true,
            rounds: 200,
            seed,
            exhaustive: EXHAUSTIVE,
            work: WORK,
        }
    }

    /// First come, first served, no improvement.
    pub fn fcfs() -> Settings {
        Settings {
            objective: Objective::Makespan,
            rule: Rule::Fcfs,
            improve: false,
            rounds: 0,
            seed: 0,
            exhaustive: 0,
            work: 0,
        }
    }
}

/// Why no orders were found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Deadlock {
    /// The robots of the conflicts that could not be ordered.
    pub robots: Vec<usize>,
}

/// The first pass: decide conflicts one at a time, the one whose robots arrive first
/// first, by `rule`. Conflicts that the times keep anyway stay undecided until the end.
fn first_pass(
    ev: &mut Eval<'_>,
    rule: Rule,
    objective: Objective,
) -> Result<(Vec<u8>, Times), Deadlock> {
    let p = ev.problem;
    let n = p.conflicts.len();
    let mut sides: Vec<Option<u8>> = vec![None; n];
    // Conflicts with one possible side are decided from the start.
    for (c, conf) in p.conflicts.iter().enumerate() {
        match (conf.possible(0), conf.possible(1)) {
            (true, false) => sides[c] = Some(0),
            (false, true) => sides[c] = Some(1),
            (false, false) => {
                return Err(Deadlock {
                    robots: vec![conf.i, conf.j],
                })
            }
            _ => {}
        }
    }
    let mut times = ev.times(&sides).ok_or_else(|| Deadlock {
        robots: forced_robots(p, &sides),
    })?;
    loop {
        // The undecided conflict that the times break and that the robots reach first.
        let mut pick: Option<(f64, usize)> = None;
        for c in (0..n).filter(|&c| sides[c].is_none()) {
            if p.holds(c, 0, &times).0 || p.holds(c, 1, &times).0 {
                continue;
            }
            let conf = &p.conflicts[c];
            let reach = times.at[conf.entry[0] as usize].min(times.at[conf.entry[1] as usize]);
            if pick.is_none_or(|(t, _)| reach < t) {
                pick = Some((reach, c));
            }
        }
        let Some((_, c)) = pick else { break };
        let conf = &p.conflicts[c];
        let first: u8 = match rule {
            Rule::Fcfs => {
                u8::from(times.at[conf.entry[1] as usize] < times.at[conf.entry[0] as usize])
            }
            Rule::Greedy => 0,
        };
        let mut best: Option<(Times, u8)> = None;
        for s in [first, 1 - first] {
            sides[c] = Some(s);
            if let Some(t) = ev.times(&sides) {
                let keep = match &best {
                    None => true,
                    Some((b, _)) => {
                        rule == Rule::Greedy
                            && better(objective.key(&t.arrivals), objective.key(&b.arrivals))
                    }
                };
                if keep {
                    best = Some((t, s));
                }
                if rule == Rule::Fcfs {
                    break;
                }
            }
        }
        let Some((t, s)) = best else {
            return Err(Deadlock {
                robots: vec![conf.i, conf.j],
            });
        };
        sides[c] = Some(s);
        times = t;
    }
    // The rest are kept by the times as they are: take the side they keep.
    let sides = sides
        .iter()
        .enumerate()
        .map(|(c, s)| s.unwrap_or_else(|| u8::from(!p.holds(c, 0, &times).0)))
        .collect();
    Ok((sides, times))
}

fn forced_robots(p: &Problem, sides: &[Option<u8>]) -> Vec<usize> {
    let mut r: Vec<usize> = p
        .conflicts
        .iter()
        .zip(sides)
        .filter(|(_, s)| s.is_some())
        .flat_map(|(c, _)| [c.i, c.j])
        .collect();
    r.sort_unstable();
    r.dedup();
    r
}

/// All combinations of the conflicts with two possible sides.
fn exhaustive(
    ev: &mut Eval<'_>,
    objective: Objective,
    budget: &Budget,
) -> Option<(Vec<u8>, Times)> {
    let p = ev.problem;
    let free: Vec<usize> = (0..p.conflicts.len())
        .filter(|&c| p.conflicts[c].possible(0) && p.conflicts[c].possible(1))
        .collect();
    let mut sides: Vec<Option<u8>> = p
        .conflicts
        .iter()
        .map(|c| Some(u8::from(!c.possible(0))))
        .collect();
    let mut best: Option<(Vec<u8>, Times)> = None;
    for bits in 0u64..(1u64 << free.len().min(32)) {
        // Under a time limit, the best combination so far.
        if budget.over() && best.is_some() {
            break;
        }
        for (k, &c) in free.iter().enumerate() {
            sides[c] = Some(((bits >> k) & 1) as u8);
        }
        if let Some(t) = ev.times(&sides) {
            if best
                .as_ref()
                .is_none_or(|(_, b)| better(objective.key(&t.arrivals), objective.key(&b.arrivals)))
            {
                best = Some((sides.iter().map(|s| s.unwrap_or(0)).collect(), t));
            }
        }
    }
    best
}

/// The first pass's orders `sides` and the first-come-first-served orders, each improved
/// by local search ([`descend`]): the better start wins, so the plan is never worse than
/// those orders.
fn two_starts(
    ev: &mut Eval<'_>,
    objective: Objective,
    mut sides: Vec<u8>,
    mut times: Times,
    budget: &Budget,
) -> (Vec<u8>, Times) {
    if let Ok((s, t)) = first_pass(ev, Rule::Fcfs, objective) {
        let mut s: Vec<Option<u8>> = s.into_iter().map(Some).collect();
        let mut t = t;
        descend(ev, objective, &mut s, &mut t, budget);
        let mut g: Vec<Option<u8>> = sides.iter().copied().map(Some).collect();
        descend(ev, objective, &mut g, &mut times, budget);
        sides = g.iter().map(|x| x.unwrap_or(0)).collect();
        if better(objective.key(&t.arrivals), objective.key(&times.arrivals)) {
            sides = s.iter().map(|x| x.unwrap_or(0)).collect();
            times = t;
        }
    }
    (sides, times)
}

/// Chooses the orders of `problem` by `settings` (see the module docs), within `budget`
/// (checked between evaluations; more time never gives worse orders).
pub fn search(problem: &Problem, settings: &Settings, budget: &Budget) -> Result<Found, Deadlock> {
    let mut ev = Eval::new(problem, settings.work);
    let objective = settings.objective;
    // A conflict that neither robot can pass first (each one's start or goal in it): no
    // plan at all, whatever the other orders.
    if let Some(c) = problem
        .conflicts
        .iter()
        .find(|c| !c.possible(0) && !c.possible(1))
    {
        return Err(Deadlock {
            robots: vec![c.i, c.j],
        });
    }
    let free = problem
        .conflicts
        .iter()
        .filter(|c| c.possible(0) && c.possible(1))
        .count();
    if settings.improve && free <= settings.exhaustive {
        return exhaustive(&mut ev, objective, budget)
            .map(|(sides, times)| Found {
                sides,
                times,
                evaluated: ev.count,
                how: "every combination of orders",
            })
            .ok_or(Deadlock {
                robots: forced_robots(problem, &vec![Some(0); problem.conflicts.len()]),
            });
    }
    let (sides, times) = first_pass(&mut ev, settings.rule, objective)?;
    if !settings.improve {
        return Ok(Found {
            sides,
            times,
            evaluated: ev.count,
            how: match settings.rule {
                Rule::Fcfs => "first come, first served",
                Rule::Greedy => "greedy, in the order the robots arrive",
            },
        });
    }
    let (sides, times) = two_starts(&mut ev, objective, sides, times, budget);
    let (rounds, seed) = (settings.rounds, settings.seed);
    let (best, best_t) = perturb(&mut ev, objective, rounds, seed, sides, times, budget);
    Ok(Found {
        sides: best.iter().map(|s| s.unwrap_or(0)).collect(),
        times: best_t,
        evaluated: ev.count,
        how: "greedy, then local search over the binding orders",
    })
}
